#include "capsule/sysid/log_series.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace capsule::sysid {
namespace {

// Index j with t_s[j] <= t < t_s[j+1] (or the last interval for t == end), moving forward
// from `hint` (the grid is increasing).
std::size_t Bracket(const std::vector<double>& t_s, double t, std::size_t hint) {
  std::size_t j = std::min(hint, t_s.size() - 2);
  while (j + 2 < t_s.size() && t_s[j + 1] <= t) ++j;
  while (j > 0 && t_s[j] > t) --j;
  return j;
}

Eigen::VectorXd Blend(const TimeSeries& s, std::size_t j, double t, Interpolation interpolation) {
  const double t0 = s.t_s[j];
  const double t1 = s.t_s[j + 1];
  if (interpolation == Interpolation::kPrevious) {
    return (t >= t1 ? s.values.row(j + 1) : s.values.row(j)).transpose();
  }
  const double a = t1 > t0 ? std::clamp((t - t0) / (t1 - t0), 0.0, 1.0) : 1.0;
  Eigen::VectorXd y0 = s.values.row(j).transpose();
  Eigen::VectorXd y1 = s.values.row(j + 1).transpose();
  if (interpolation == Interpolation::kQuaternion) {
    if (y0.dot(y1) < 0.0) y1 = -y1;
    Eigen::VectorXd q = (1.0 - a) * y0 + a * y1;
    const double n = q.norm();
    return n > 0.0 ? Eigen::VectorXd(q / n) : y0;
  }
  return (1.0 - a) * y0 + a * y1;
}

}  // namespace

bool ParseLogMode(std::string_view text, formats::Mode* mode) {
  const std::optional<formats::Mode> m = formats::ModeFromString(text);
  if (!m || static_cast<int>(*m) >= formats::kOnboardModeCount) return false;
  *mode = *m;
  return true;
}

double TimeSeries::MeanRateHz() const {
  if (size() < 2 || end_s() <= begin_s()) return 0.0;
  return static_cast<double>(size() - 1) / (end_s() - begin_s());
}

const std::vector<LogSignal>& LogSignals() {
  static const std::vector<LogSignal> kSignals = {
      {"gyro_rad_s", &LogSeries::gyro_rad_s, Interpolation::kLinear},
      {"accel_mps2", &LogSeries::accel_mps2, Interpolation::kLinear},
      {"attitude_wxyz", &LogSeries::attitude_wxyz, Interpolation::kQuaternion},
      {"position_m", &LogSeries::position_m, Interpolation::kLinear},
      {"velocity_mps", &LogSeries::velocity_mps, Interpolation::kLinear},
      {"motor_cmd", &LogSeries::motor_cmd, Interpolation::kLinear},
      {"thrust_n", &LogSeries::thrust_n, Interpolation::kLinear},
      {"servo_cmd_rad", &LogSeries::servo_cmd_rad, Interpolation::kLinear},
      {"servo_rad", &LogSeries::servo_rad, Interpolation::kLinear},
      {"servo_rate_rad_s", &LogSeries::servo_rate_rad_s, Interpolation::kLinear},
      {"wheel_cmd_rad_s", &LogSeries::wheel_cmd_rad_s, Interpolation::kLinear},
      {"battery_v", &LogSeries::battery_v, Interpolation::kLinear},
      {"battery_a", &LogSeries::battery_a, Interpolation::kLinear},
      {"mode", &LogSeries::mode, Interpolation::kPrevious},
  };
  return kSignals;
}

Eigen::VectorXd Interpolate(const TimeSeries& series, double t_s, Interpolation interpolation) {
  if (series.empty() || t_s < series.begin_s() || t_s > series.end_s()) {
    std::ostringstream os;
    os << "time " << t_s << " s is outside the series";
    if (!series.empty()) os << " [" << series.begin_s() << ", " << series.end_s() << "] s";
    throw std::out_of_range(os.str());
  }
  if (series.size() == 1) return series.values.row(0).transpose();
  return Blend(series, Bracket(series.t_s, t_s, 0), t_s, interpolation);
}

namespace {

double MedianInterval(const TimeSeries& ts) {
  std::vector<double> dt(ts.size() - 1);
  for (std::size_t i = 0; i + 1 < ts.size(); ++i) dt[i] = ts.t_s[i + 1] - ts.t_s[i];
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

bool IsAuxiliary(const AlignOptions& o, TimeSeries LogSeries::*signal) {
  return std::find(o.auxiliary.begin(), o.auxiliary.end(), signal) != o.auxiliary.end();
}

// The span [begin, end] every present measured signal covers; throws naming the spans when
// none. A single-sample signal cannot be aligned.
std::pair<double, double> CommonSpan(const LogSeries& log, const AlignOptions& o) {
  double begin = -1e300;
  double end = 1e300;
  std::string spans;
  for (const LogSignal& s : LogSignals()) {
    const TimeSeries& ts = log.*s.member;
    if (ts.empty()) continue;
    if (ts.size() < 2) {
      throw std::invalid_argument(log.source + ": signal " + std::string(s.name) +
                                  " has a single sample; cannot align it");
    }
    if (IsAuxiliary(o, s.member)) continue;
    begin = std::max(begin, ts.begin_s());
    end = std::min(end, ts.end_s());
    std::ostringstream os;
    os << (spans.empty() ? "" : ", ") << s.name << " [" << ts.begin_s() << ", " << ts.end_s() << "] s";
    spans += os.str();
  }
  if (spans.empty()) throw std::invalid_argument(log.source + ": the log has no signals to align");
  if (!(end > begin)) {
    throw std::invalid_argument(log.source + ": the signals do not overlap in time: " + spans);
  }
  return {begin, end};
}

SignalTiming TimingOf(const LogSignal& s, const TimeSeries& in, const AlignOptions& o, double begin, double end) {
  SignalTiming timing;
  timing.name = s.name;
  timing.median_interval_s = MedianInterval(in);
  timing.max_gap_s = std::max(o.max_gap_s, o.gap_intervals * timing.median_interval_s);
  for (std::size_t i = 0; i + 1 < in.size(); ++i) {
    const double gap = in.t_s[i + 1] - in.t_s[i];
    if (gap > timing.max_gap_s && in.t_s[i + 1] > begin && in.t_s[i] < end) {
      ++timing.dropouts;
      timing.dropout_s += gap;
    }
  }
  return timing;
}

}  // namespace

const std::vector<bool>* AlignedLog::AuxiliaryValid(TimeSeries LogSeries::*signal) const {
  for (const auto& [member, v] : auxiliary_valid) {
    if (member == signal) return &v;
  }
  return nullptr;
}

AlignedLog AlignLog(const LogSeries& log, const AlignOptions& options) {
  if (!(options.rate_hz > 0.0 && options.rate_hz <= 1e5)) {
    throw std::invalid_argument("alignment rate must be in (0, 1e5] Hz");
  }
  if (!(options.max_gap_s > 0.0)) throw std::invalid_argument("alignment max_gap_s must be > 0");
  if (!(options.gap_intervals >= 1.0)) throw std::invalid_argument("alignment gap_intervals must be >= 1");
  const auto [begin, end] = CommonSpan(log, options);
  std::size_t samples = 0;
  for (const LogSignal& s : LogSignals()) samples = std::max(samples, (log.*s.member).t_s.size());
  const double rows = std::floor((end - begin) * options.rate_hz) + 1;
  if (!(rows <= kMaxAlignedRowsPerSample * static_cast<double>(samples)) || !(rows <= kMaxAlignedRows)) {
    std::ostringstream m;
    m << "the log's common span of " << end - begin << " s at " << options.rate_hz << " Hz asks for " << rows
      << " rows, more than " << (rows > kMaxAlignedRows ? kMaxAlignedRows : kMaxAlignedRowsPerSample * samples)
      << (rows > kMaxAlignedRows ? "" : " (100 for each of its densest signal's samples)")
      << ": are its timestamps in seconds?";
    throw std::invalid_argument(m.str());
  }
  AlignedLog out;
  const std::size_t n = static_cast<std::size_t>(rows);
  out.t_s.resize(n);
  for (std::size_t k = 0; k < n; ++k) out.t_s[k] = begin + static_cast<double>(k) / options.rate_hz;
  out.valid.assign(n, true);
  out.series.source = log.source;
  out.series.notes = log.notes;
  out.series.motor_unit = log.motor_unit;
  for (const LogSignal& s : LogSignals()) {
    const TimeSeries& in = log.*s.member;
    if (in.empty()) continue;
    const SignalTiming timing = TimingOf(s, in, options, begin, end);
    out.timing.push_back(timing);
    const bool auxiliary = IsAuxiliary(options, s.member);
    if (auxiliary) out.auxiliary_valid.emplace_back(s.member, std::vector<bool>(n, true));
    std::vector<bool>& valid = auxiliary ? out.auxiliary_valid.back().second : out.valid;
    TimeSeries& res = out.series.*s.member;
    res.t_s = out.t_s;
    res.values.resize(static_cast<Eigen::Index>(n), in.values.cols());
    std::size_t j = 0;
    for (std::size_t k = 0; k < n; ++k) {
      // An auxiliary signal holds its end values outside its span, where it is invalid.
      const double t = std::clamp(out.t_s[k], in.begin_s(), in.end_s());
      j = Bracket(in.t_s, t, j);
      res.values.row(static_cast<Eigen::Index>(k)) = Blend(in, j, t, s.interpolation).transpose();
      const bool outside = out.t_s[k] < in.begin_s() || out.t_s[k] > in.end_s();
      // Strictly inside a gap: the samples at its ends are measurements.
      const bool in_gap = in.t_s[j + 1] - in.t_s[j] > timing.max_gap_s && t > in.t_s[j] && t < in.t_s[j + 1];
      if (outside || in_gap) valid[k] = false;
    }
  }
  return out;
}

LogSeries CropLog(const LogSeries& log, double begin_s, double end_s) {
  LogSeries out = log;
  for (const LogSignal& signal : LogSignals()) {
    const TimeSeries& in = log.*signal.member;
    TimeSeries& cut = out.*signal.member;
    if (in.empty()) continue;
    std::vector<Eigen::Index> rows;
    for (std::size_t j = 0; j < in.size(); ++j) {
      const bool held_into = signal.interpolation == Interpolation::kPrevious && in.t_s[j] < begin_s &&
                             (j + 1 == in.size() || in.t_s[j + 1] > begin_s);
      if (held_into || (in.t_s[j] >= begin_s && in.t_s[j] <= end_s)) rows.push_back(static_cast<Eigen::Index>(j));
    }
    cut.t_s.clear();
    cut.values.resize(static_cast<Eigen::Index>(rows.size()), in.values.cols());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      cut.t_s.push_back(in.t_s[static_cast<std::size_t>(rows[r])]);
      cut.values.row(static_cast<Eigen::Index>(r)) = in.values.row(rows[r]);
    }
  }
  return out;
}

LogSeries SelectSignals(const LogSeries& log, std::initializer_list<TimeSeries LogSeries::*> signals) {
  LogSeries used;
  used.source = log.source;
  used.motor_unit = log.motor_unit;
  for (TimeSeries LogSeries::*signal : signals) used.*signal = log.*signal;
  return used;
}

AlignOptions FitAlignment(double rate_hz) {
  AlignOptions align;
  align.rate_hz = rate_hz;
  align.max_gap_s = 5.0 / rate_hz;
  return align;
}

bool InMode(const AlignedLog& a, std::size_t k, formats::Mode mode) {
  const std::vector<bool>* mode_valid = a.AuxiliaryValid(&LogSeries::mode);
  return a.valid[k] && (mode_valid == nullptr || (*mode_valid)[k]) && !a.series.mode.empty() &&
         static_cast<formats::Mode>(static_cast<int>(a.series.mode.values(static_cast<Eigen::Index>(k), 0))) == mode;
}

}  // namespace capsule::sysid
