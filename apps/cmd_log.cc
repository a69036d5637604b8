// The sysid commands. capsule log: summarise a flight log (PX4 ULog or the flight-log CSV)
// and export a ULog topic as CSV. capsule fit: identify the robot's aerial parameters from
// a log and write the fitted robot file. The work is in sysid/; this file wires and prints.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/formats/output_file.h"
#include "capsule/report/time_plot.h"
#include "capsule/robot/robot_file.h"
#include "capsule/sysid/aerial_fit.h"
#include "capsule/sysid/flight_csv.h"
#include "capsule/sysid/csv_column_map.h"
#include "capsule/sysid/log_series.h"
#include "capsule/sysid/px4_log_series.h"
#include "capsule/sysid/robot_fit.h"
#include "capsule/sysid/ulog.h"
#include "command.h"

namespace capsule::apps {
namespace {

using sysid::Ulog;

bool IsUlogFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CommandError(kExitBadInput, path + ": cannot open the file");
  char magic[4] = {0, 0, 0, 0};
  in.read(magic, 4);
  return in.gcount() == 4 && std::string(magic, 4) == "ULog";
}


std::string Seconds(double s) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << s;
  return os.str();
}

std::string Num(double v) {
  std::ostringstream os;
  os << std::setprecision(9) << v;
  return os.str();
}

// Seconds since the log's start.
double SinceStart(const Ulog& log, std::uint64_t t_us) {
  return (static_cast<double>(t_us) - static_cast<double>(log.start_time_us())) * 1e-6;
}

// Mean sample rate of a topic over its span (0 for a single sample).
double RateHz(const sysid::UlogTopic& t) {
  const double span_s =
      (static_cast<double>(t.timestamps_us().back()) - static_cast<double>(t.timestamps_us().front())) * 1e-6;
  return span_s > 0 ? static_cast<double>(t.count() - 1) / span_s : 0.0;
}

struct DropoutTotals {
  double total_s = 0.0;
  double max_s = 0.0;
};

DropoutTotals Dropouts(const Ulog& log) {
  DropoutTotals d;
  for (const auto& dropout : log.dropouts()) {
    d.total_s += dropout.duration_s;
    d.max_s = std::max(d.max_s, dropout.duration_s);
  }
  return d;
}

nlohmann::json UlogJson(const std::string& path, const Ulog& log) {
  auto rel_s = [&](std::uint64_t t_us) { return SinceStart(log, t_us); };
  nlohmann::json topics = nlohmann::json::array();
  for (const auto& t : log.topics()) {
    topics.push_back({{"name", t.name()},
                      {"instance", t.instance()},
                      {"count", t.count()},
                      {"rate_hz", RateHz(t)},
                      {"first_s", rel_s(t.timestamps_us().front())},
                      {"last_s", rel_s(t.timestamps_us().back())},
                      {"message_size_bytes", t.message_size()},
                      {"fields", t.fields().size()}});
  }
  nlohmann::json info = nlohmann::json::object();
  for (const auto& i : log.info()) info[i.key] = i.ToString();
  nlohmann::json params = nlohmann::json::object();
  for (const auto& p : log.parameters()) params[p.name] = p.value;
  nlohmann::json changes = nlohmann::json::array();
  for (const auto& c : log.parameter_changes()) {
    changes.push_back({{"t_s", rel_s(c.timestamp_us)}, {"name", c.parameter.name}, {"value", c.parameter.value}});
  }
  nlohmann::json messages = nlohmann::json::array();
  for (const auto& m : log.log_messages()) {
    nlohmann::json j = {{"t_s", rel_s(m.timestamp_us)}, {"level", m.LevelName()}, {"text", m.text}};
    if (m.tagged) j["tag"] = m.tag;
    messages.push_back(j);
  }
  nlohmann::json dropouts = nlohmann::json::array();
  for (const auto& d : log.dropouts()) dropouts.push_back({{"t_s", rel_s(d.timestamp_us)}, {"duration_s", d.duration_s}});
  nlohmann::json warnings = nlohmann::json::array();
  for (const auto& w : log.warnings()) warnings.push_back({{"offset_bytes", w.offset}, {"text", w.text}});
  return {{"file", path},
          {"format", "ulog"},
          {"version", log.version()},
          {"file_bytes", log.stats().file_bytes},
          {"start_time_s", static_cast<double>(log.start_time_us()) * 1e-6},
          {"duration_s", log.duration_s()},
          {"info", info},
          {"topics", topics},
          {"parameter_count", log.parameters().size()},
          {"parameters", params},
          {"parameter_changes", changes},
          {"default_parameter_count", log.default_parameters().size()},
          {"dropouts", dropouts},
          {"dropout_total_s", Dropouts(log).total_s},
          {"log_messages", messages},
          {"sync_count", log.sync_count()},
          {"appended_offsets_bytes", log.appended_offsets()},
          {"warnings", warnings}};
}

void PrintUlog(const std::string& path, const Ulog& log, bool all_parameters) {
  auto rel_s = [&](std::uint64_t t_us) { return SinceStart(log, t_us); };
  const DropoutTotals dropouts = Dropouts(log);
  std::cout << path << ": PX4 ULog version " << int{log.version()} << ", " << log.stats().file_bytes << " bytes\n";
  for (const char* key : {"sys_name", "ver_hw", "ver_sw", "ver_sw_branch"}) {
    if (const auto* i = log.FindInfo(key)) std::cout << "  " << key << ": " << i->ToString() << "\n";
  }
  std::cout << "start " << Seconds(static_cast<double>(log.start_time_us()) * 1e-6) << " s after boot, duration "
            << Seconds(log.duration_s()) << " s\n";
  std::cout << "dropouts: " << log.dropouts().size() << ", total " << Seconds(dropouts.total_s) << " s, max "
            << Seconds(dropouts.max_s) << " s\n";
  std::cout << "topics: " << log.topics().size() << "\n";
  std::cout << "  " << std::left << std::setw(40) << "name" << std::right << std::setw(9) << "instance"
            << std::setw(9) << "count" << std::setw(11) << "rate_hz" << "\n";
  for (const auto& t : log.topics()) {
    std::cout << "  " << std::left << std::setw(40) << t.name() << std::right << std::setw(9) << int{t.instance()}
              << std::setw(9) << t.count() << std::setw(11) << std::fixed << std::setprecision(1) << RateHz(t)
              << "\n";
    std::cout.unsetf(std::ios::floatfield);
  }
  std::cout << "parameters: " << log.parameters().size() << " (" << log.parameter_changes().size()
            << " changes during the log, " << log.default_parameters().size() << " default values)\n";
  if (all_parameters) {
    for (const auto& p : log.parameters()) std::cout << "  " << p.name << " = " << Num(p.value) << "\n";
  }
  for (const auto& c : log.parameter_changes()) {
    std::cout << "  at " << Seconds(rel_s(c.timestamp_us)) << " s: " << c.parameter.name << " = "
              << Num(c.parameter.value) << "\n";
  }
  std::cout << "logged strings: " << log.log_messages().size() << "\n";
  for (const auto& m : log.log_messages()) {
    std::cout << "  " << Seconds(rel_s(m.timestamp_us)) << " s " << m.LevelName() << ": " << m.text << "\n";
  }
  for (const auto& w : log.warnings()) std::cerr << "warning: byte " << w.offset << ": " << w.text << "\n";
}

void UlogInfo(const std::string& path, const Ulog& log, bool json, bool all_parameters) {
  if (json) {
    PrintJson(UlogJson(path, log));
  } else {
    PrintUlog(path, log, all_parameters);
  }
}

// A CSV log, through the column mapping at columns_path when one is given.
sysid::FlightCsv ReadCsv(const std::string& path, const std::string& columns_path) {
  if (columns_path.empty()) return sysid::ReadFlightCsv(path);
  const sysid::CsvColumnMap map = sysid::LoadCsvColumnMap(columns_path);
  return sysid::ReadFlightCsv(path, &map);
}

void CsvInfo(const std::string& path, const std::string& columns_path, bool json) {
  const sysid::FlightCsv csv = ReadCsv(path, columns_path);
  const sysid::LogSeries& s = csv.series;
  double first = 0.0;
  double last = 0.0;
  bool any = false;
  nlohmann::json topics = nlohmann::json::array();
  for (const auto& sig : sysid::LogSignals()) {
    const sysid::TimeSeries& ts = s.*sig.member;
    if (ts.empty()) continue;
    first = any ? std::min(first, ts.begin_s()) : ts.begin_s();
    last = any ? std::max(last, ts.end_s()) : ts.end_s();
    any = true;
    topics.push_back({{"name", sig.name}, {"instance", 0}, {"count", ts.size()}, {"rate_hz", ts.MeanRateHz()},
                      {"components", ts.dims()}});
  }
  // Time spent in each mode (zero-order hold of the mode column).
  nlohmann::json modes = nlohmann::json::object();
  for (std::size_t i = 0; i + 1 < s.mode.size(); ++i) {
    const auto name = std::string(formats::ToString(static_cast<formats::Mode>(static_cast<int>(s.mode.values(i, 0)))));
    modes[name] = modes.value(name, 0.0) + (s.mode.t_s[i + 1] - s.mode.t_s[i]);
  }
  const double duration_s = last - first;
  if (json) {
    PrintJson({{"file", path},
               {"format", "csv"},
               {"rows", csv.rows},
               {"duration_s", duration_s},
               {"columns", csv.columns},
               {"topics", topics},
               {"mode_durations_s", modes},
               {"warnings", csv.warnings}});
    return;
  }
  std::cout << path << ": flight-log CSV, " << csv.rows << " rows, " << csv.columns.size() << " columns\n";
  std::cout << "duration " << Seconds(duration_s) << " s\n";
  std::cout << "signals:\n";
  for (const auto& t : topics) {
    std::cout << "  " << std::left << std::setw(20) << t["name"].get<std::string>() << std::right << std::setw(9)
              << t["count"].get<std::size_t>() << " samples " << std::fixed << std::setprecision(1) << std::setw(8)
              << t["rate_hz"].get<double>() << " Hz\n";
    std::cout.unsetf(std::ios::floatfield);
  }
  for (const auto& [mode, d] : modes.items()) std::cout << "mode " << mode << ": " << Seconds(d.get<double>()) << " s\n";
  for (const auto& w : csv.warnings) std::cerr << "warning: " << w << "\n";
}

// Integers exactly, floats with enough digits to read back the same value.
void WriteValue(std::ostream& out, const sysid::UlogField& f, double v) {
  char buf[32];
  switch (f.type) {
    case sysid::UlogType::kFloat: std::snprintf(buf, sizeof(buf), "%.9g", v); break;
    case sysid::UlogType::kDouble: std::snprintf(buf, sizeof(buf), "%.17g", v); break;
    default: std::snprintf(buf, sizeof(buf), "%.0f", v); break;
  }
  out << buf;
}

void Export(const std::string& path, const std::string& topic_name, int instance, const std::string& out_path,
            bool json) {
  if (!IsUlogFile(path)) throw CommandError(kExitBadInput, path + ": log export reads PX4 ULog files only");
  if (instance < 0 || instance > 255) throw CommandError(kExitBadInput, "--instance must be 0 to 255");
  RefuseOutputsOverInputs({{"--out", out_path}}, {{"FILE", path}});
  const Ulog log = sysid::ReadUlogFile(path);
  const sysid::UlogTopic* topic = nullptr;
  try {
    topic = &log.Topic(topic_name, static_cast<std::uint8_t>(instance));
  } catch (const std::invalid_argument& e) {
    throw CommandError(kExitBadInput, e.what());
  }
  std::ostringstream out;
  const auto& fields = topic->fields();
  for (std::size_t k = 0; k < fields.size(); ++k) out << (k ? "," : "") << fields[k].name;
  out << "\n";
  for (std::size_t i = 0; i < topic->count(); ++i) {
    for (std::size_t k = 0; k < fields.size(); ++k) {
      if (k) out << ",";
      WriteValue(out, fields[k], topic->Value(i, fields[k]));
    }
    out << "\n";
  }
  formats::WriteFileAtomically(out_path, out.str());  // formats::OutputError (exit 1) when it cannot
  if (json) {
    PrintJson({{"file", path}, {"topic", topic_name}, {"instance", instance}, {"rows", topic->count()},
               {"columns", fields.size()}, {"out", out_path}});
  } else {
    std::cout << "wrote " << topic->count() << " rows x " << fields.size() << " columns of " << topic_name
              << " instance " << instance << " to " << out_path << "\n";
  }
}


// --columns maps a CSV's columns; a ULog has its own names.
void CheckColumnsForCsv(const std::string& path, const std::string& columns_path) {
  if (!columns_path.empty() && IsUlogFile(path)) {
    throw CommandError(kExitBadInput, path + ": --columns maps a CSV's columns; a ULog is read by its topics");
  }
}

sysid::LogSeries ReadLogSeries(const std::string& path, const std::string& columns_path) {
  CheckColumnsForCsv(path, columns_path);
  if (IsUlogFile(path)) return sysid::LogSeriesFromUlog(sysid::ReadUlogFile(path));
  return ReadCsv(path, columns_path).series;
}

// Measured against predicted specific force and angular acceleration, one panel an axis.
void DrawFitPng(const sysid::AerialFitResult& fit, const std::string& log_path, const std::string& png_path) {
  const sysid::AerialPrediction& pr = fit.prediction;
  report::TimeFigure figure;
  // gnuplot's enhanced text reads _ as a subscript; \_ is a plain underscore.
  const std::size_t slash = log_path.find_last_of('/');
  std::string name;
  for (char c : log_path.substr(slash == std::string::npos ? 0 : slash + 1)) {
    if (c == '_') name += '\\';
    name += c;
  }
  figure.title = "capsule fit: " + name + " (" + fit.model + "), measured and predicted by the fitted model";
  const char* axis[3] = {"x", "y", "z"};
  auto column = [](const Eigen::MatrixXd& m, int c) {
    std::vector<double> v(static_cast<std::size_t>(m.rows()));
    for (Eigen::Index r = 0; r < m.rows(); ++r) v[static_cast<std::size_t>(r)] = m(r, c);
    return v;
  };
  // One panel an axis of a signal: y label `before` axis `after`.
  auto add_panels = [&](const char* before, const char* after, const Eigen::MatrixXd& measured,
                        const Eigen::MatrixXd& predicted) {
    for (int c = 0; c < 3; ++c) {
      report::Panel panel;
      panel.y_label = std::string(before) + axis[c] + after;
      panel.series.push_back({"measured", pr.t_s, column(measured, c)});
      panel.series.push_back({"predicted", pr.t_s, column(predicted, c)});
      figure.panels.push_back(panel);
    }
  };
  add_panels("f_", " (m/s^2)", pr.measured_force_mps2, pr.predicted_force_mps2);
  add_panels("dw_", "/dt (rad/s^2)", pr.measured_angular_accel_rad_s2, pr.predicted_angular_accel_rad_s2);
  // The segmentation along the log, one level and one key entry a phase (a NaN ends each
  // span's line): only air is fitted.
  report::Panel phases;
  phases.y_label = "phase";
  const std::pair<sysid::FlightPhase, double> levels[] = {{sysid::FlightPhase::kAir, 3},
                                                          {sysid::FlightPhase::kContact, 2},
                                                          {sysid::FlightPhase::kGround, 1},
                                                          {sysid::FlightPhase::kExcluded, 0}};
  for (const auto& [phase, level] : levels) {
    report::Series steps{std::string(sysid::FlightPhaseName(phase)), {}, {}};
    for (const sysid::PhaseSpan& span : fit.phases.spans) {
      if (span.phase != phase) continue;
      steps.t_s.insert(steps.t_s.end(), {span.begin_s, span.end_s, span.end_s});
      steps.y.insert(steps.y.end(), {level, level, std::nan("")});
    }
    if (!steps.t_s.empty()) phases.series.push_back(steps);
  }
  figure.panels.push_back(phases);
  figure.panel_height_px = 180;
  try {
    report::WriteTimeFigurePng(figure, png_path);
  } catch (const std::runtime_error& e) {  // report::PlotError, formats::OutputError
    throw CommandError(kExitFailed, png_path + ": " + e.what());
  }
}

// Unwritable outputs are bad input, found before the fit rather than after it.
void CheckWritable(const std::vector<const std::string*>& paths) {
  for (const std::string* path : paths) {
    if (path->empty()) continue;
    const bool existed = static_cast<bool>(std::ifstream(*path));
    if (!std::ofstream(*path, std::ios::app)) throw CommandError(kExitBadInput, *path + ": cannot write the file");
    if (!existed) std::remove(path->c_str());
  }
}

// The fitted file's comments: one a key; an array key (body.inertia_kg_m2[i]) lists its
// entries' sigmas.
std::map<std::string, std::string> FitComments(const sysid::RobotFitResult& all, const std::string& log_path) {
  std::map<std::string, std::vector<const sysid::FitParameter*>> by_key;
  for (const auto& sp : all.parameters) {
    by_key[sp.parameter.key.substr(0, sp.parameter.key.find('['))].push_back(&sp.parameter);
  }
  std::map<std::string, std::string> comments;
  for (const auto& [key, entries] : by_key) {
    std::ostringstream c;
    c << std::setprecision(3) << "capsule fit from " << log_path << ": ";
    for (std::size_t i = 0; i < entries.size(); ++i) {
      if (i) c << ", ";
      if (entries[i]->identifiable) {
        c << "+- " << entries[i]->sigma;
      } else {
        c << "not identifiable, prior kept";
      }
    }
    if (entries.front()->identifiable || entries.size() > 1) c << " (1 sigma)";
    comments[key] = c.str();
  }
  return comments;
}

std::string StatusName(sysid::FitStatus status) {
  switch (status) {
    case sysid::FitStatus::kConverged:
      return "converged";
    case sysid::FitStatus::kNotConverged:
      return "not_converged";
    case sysid::FitStatus::kNotEnoughData:
      return "not_enough_data";
    case sysid::FitStatus::kFailed:
      return "failed";
  }
  return "failed";
}

// The in-air detection along the log: seconds per phase and the spans in time order.
nlohmann::json PhasesJson(const sysid::FlightPhases& phases) {
  nlohmann::json spans = nlohmann::json::array();
  for (const sysid::PhaseSpan& span : phases.spans) {
    spans.push_back({{"phase", sysid::FlightPhaseName(span.phase)}, {"begin_s", span.begin_s}, {"end_s", span.end_s}});
  }
  nlohmann::json seconds;
  for (sysid::FlightPhase ph : {sysid::FlightPhase::kAir, sysid::FlightPhase::kGround, sysid::FlightPhase::kContact,
                                sysid::FlightPhase::kExcluded}) {
    seconds[std::string(sysid::FlightPhaseName(ph)) + "_s"] = phases.seconds[static_cast<int>(ph)];
  }
  return {{"seconds", seconds}, {"spans", spans}, {"thrust_scale", phases.thrust_scale}, {"votes", phases.votes}};
}

// What `capsule fit --json` prints.
nlohmann::json FitJson(const sysid::RobotFitResult& all, const std::string& log_path, const std::string& out_path,
                       const std::string& png_path, bool converged, bool draw, const sysid::PhaseOptions& window) {
  auto bound = [](double t_s) { return std::isfinite(t_s) ? nlohmann::json(t_s) : nlohmann::json(nullptr); };
  const sysid::AerialFitResult& fit = all.aerial;

  auto error_json = [](const sysid::PredictionError& e) {
    return nlohmann::json{{"specific_force_mps2", e.specific_force_mps2},
                          {"angular_accel_rad_s2", e.angular_accel_rad_s2},
                          {"samples", e.samples}};
  };
  nlohmann::json params = nlohmann::json::array();
  for (const auto& sp : all.parameters) {
    const sysid::FitParameter& p = sp.parameter;
    params.push_back({{"name", p.key},
                      {"prior", p.prior},
                      {"estimate", p.identifiable ? nlohmann::json(p.estimate) : nlohmann::json(nullptr)},
                      {"sigma", p.identifiable ? nlohmann::json(p.sigma) : nlohmann::json(nullptr)},
                      {"identifiable", p.identifiable},
                      {"reason", p.identifiable ? nlohmann::json(nullptr) : nlohmann::json(p.reason)},
                      {"source", sp.source}});
  }
  return {{"status", StatusName(all.status)},
          {"failure", all.failure.empty() ? nlohmann::json(nullptr) : nlohmann::json(all.failure)},
          {"summary", all.summary},
          {"log", log_path},
          {"window_s", {bound(window.window_begin_s), bound(window.window_end_s)}},
          {"out", converged ? nlohmann::json(out_path) : nlohmann::json(nullptr)},
          {"png", draw ? nlohmann::json(png_path) : nlohmann::json(nullptr)},
          {"wheel", {{"ran", all.wheel_ran},
                     {"windows", all.wheel.windows},
                     {"wheel_time_s", all.wheel.wheel_time_s},
                     {"momentum_rms_n_s", {{"prior", all.wheel.prior_rms_n_s}, {"fitted", all.wheel.fitted_rms_n_s}}}}},
          {"servo", {{"ran", all.servo_ran}, {"delay_s", all.servo.delay_s}, {"steps", all.servo.steps}}},
          {"aerial_ran", all.aerial_ran},
          {"model", fit.model},
          {"air_time_s", fit.air_time_s},
          {"phases", PhasesJson(fit.phases)},
          {"gyro_delay_s", fit.gyro_delay_s},
          {"accel_delay_s", fit.accel_delay_s},
          {"accel_bias_mps2", fit.accel_bias_mps2},
          {"parameters", params},
          {"prediction_error", {{"prior", error_json(fit.prior_error)}, {"fitted", error_json(fit.fitted_error)}}}};
}

// The table of parameters and the aerial fit's delays, bias and prediction errors.
void PrintFit(const sysid::RobotFitResult& all) {
  const sysid::AerialFitResult& fit = all.aerial;
  auto cell = [](double v) {
    std::ostringstream os;
    os << std::setprecision(5) << v;
    return os.str();
  };
  std::cout << "model: " << fit.model << " (robot file airframe)\n";
  std::cout << std::left << std::setw(32) << "parameter" << std::right << std::setw(12) << "prior" << std::setw(12)
            << "estimate" << std::setw(12) << "1-sigma" << "  from\n";
  for (const auto& sp : all.parameters) {
    const sysid::FitParameter& p = sp.parameter;
    std::cout << std::left << std::setw(32) << p.key << std::right << std::setw(12) << cell(p.prior);
    if (p.identifiable) {
      std::cout << std::setw(12) << cell(p.estimate) << std::setw(12) << cell(p.sigma) << "  " << sp.source << "\n";
    } else {
      std::cout << "  not identifiable from this log (" << sp.source << ")"
                << (p.reason.empty() ? "" : ": " + p.reason) << "\n";
    }
  }
  if (!all.aerial_ran) return;
  std::cout << "gyro delay " << fit.gyro_delay_s * 1e3 << " ms, accelerometer delay " << fit.accel_delay_s * 1e3
            << " ms, accelerometer bias (" << fit.accel_bias_mps2[0] << ", " << fit.accel_bias_mps2[1] << ", "
            << fit.accel_bias_mps2[2] << ") m/s^2\n";
  std::cout << "prediction error (RMS): specific force " << Num(fit.prior_error.specific_force_mps2) << " -> "
            << Num(fit.fitted_error.specific_force_mps2) << " m/s^2, angular acceleration "
            << Num(fit.prior_error.angular_accel_rad_s2) << " -> " << Num(fit.fitted_error.angular_accel_rad_s2)
            << " rad/s^2\n";
}

// With --json, an error after the options are read still prints one object.
nlohmann::json ErrorJson(const std::string& what, ExitCode code, const std::string& log_path) {
  return {{"status", code == kExitBadInput ? "bad_input" : "failed"},
          {"failure", what},
          {"log", log_path},
          {"out", nullptr},
          {"exit_code", static_cast<int>(code)}};
}

// --window T0:T1 into the in-air detection's window.
void ParseWindow(const std::string& text, sysid::PhaseOptions* phases) {
  const std::size_t colon = text.find(':');
  bool ok = colon != std::string::npos;
  double t0 = 0, t1 = 0;
  try {
    std::size_t used0 = 0, used1 = 0;
    if (ok) {
      t0 = std::stod(text.substr(0, colon), &used0);
      t1 = std::stod(text.substr(colon + 1), &used1);
      ok = used0 == colon && used1 == text.size() - colon - 1 && std::isfinite(t0) && std::isfinite(t1) && t0 < t1;
    }
  } catch (const std::exception&) {
    ok = false;
  }
  if (!ok) throw CommandError(kExitBadInput, "--window '" + text + "': expected T0:T1 in s with T0 < T1 (e.g. 4:20.5)");
  phases->window_begin_s = t0;
  phases->window_end_s = t1;
}

// Fits, writes and prints; *printed says whether the result's JSON object is out.
void FitAndReport(const std::string& log_path, const std::string& columns_path, const RobotOptions& robot_opts,
                  const std::string& out_path, const std::string& png_path, bool json,
                  const sysid::RobotFitOptions& options, bool* printed) {
  RefuseOutputsOverInputs({{"--out", out_path}, {"--png", png_path}},
                          {{"--log", log_path}, {"--columns", columns_path}, robot_opts.Input()});
  const robot::Robot prior = robot_opts.Load();
  const sysid::LogSeries log = ReadLogSeries(log_path, columns_path);
  CheckWritable({&out_path, &png_path});
  if (!json) std::cerr << "fitting " << log_path << " ...\n";
  sysid::RobotFitResult all;
  try {
    all = sysid::FitRobot(log, prior, options);
  } catch (const std::invalid_argument& e) {
    throw CommandError(kExitBadInput, e.what());
  }
  const bool converged = all.status == sysid::FitStatus::kConverged;
  // A failed fit writes nothing: neither a robot file nor a picture that looks like a fit.
  const bool draw = !png_path.empty() && all.aerial_ran && all.status != sysid::FitStatus::kFailed;
  if (draw) DrawFitPng(all.aerial, log_path, png_path);
  if (converged) {
    try {
      formats::WriteFileAtomically(out_path, robot::EmitRobotYaml(all.fitted, FitComments(all, log_path)));
    } catch (const formats::OutputError& e) {
      throw CommandError(kExitFailed, e.what());
    }
  }
  if (json) {
    PrintJson(FitJson(all, log_path, out_path, png_path, converged, draw, options.aerial.phases));
    *printed = true;
  } else if (all.status != sysid::FitStatus::kNotEnoughData) {
    PrintFit(all);
    std::cout << all.summary << "\n";
    if (converged) std::cout << "wrote " << out_path << "\n";
    if (draw) std::cout << "wrote " << png_path << "\n";
  }
  if (!png_path.empty() && !draw) {
    std::cerr << (all.status == sysid::FitStatus::kFailed ? "the fit failed" : "no in-air fit") << ", so no picture: "
              << png_path << " not written\n";
  }
  switch (all.status) {
    case sysid::FitStatus::kConverged:
      return;
    case sysid::FitStatus::kNotEnoughData:
      throw CommandError(kExitFailed, all.summary);
    case sysid::FitStatus::kFailed:
      throw CommandError(kExitFailed, "the fit failed, " + out_path + " not written: " + all.failure);
    case sysid::FitStatus::kNotConverged:
      throw CommandError(kExitFailed, "the fit did not converge: " + all.summary);
  }
}

void Fit(const std::string& log_path, const std::string& columns_path, const RobotOptions& robot_opts,
         const std::string& out_path, const std::string& png_path, bool json, const sysid::RobotFitOptions& options) {
  bool printed = false;
  try {
    FitAndReport(log_path, columns_path, robot_opts, out_path, png_path, json, options, &printed);
  } catch (const CommandError& e) {
    if (json && !printed) PrintJson(ErrorJson(e.what(), e.code(), log_path));
    throw;
  } catch (const InputError& e) {  // a robot file, a log (exit 2 in RunCommandLine)
    if (json && !printed) PrintJson(ErrorJson(e.what(), kExitBadInput, log_path));
    throw;
  }
}

void AddFitCommand(CLI::App& app) {
  auto* fit = app.add_subcommand(
      "fit",
      "Identify the robot's parameters from a log: aerial (thrust curve, inertia, H, drag, motor lag; the rotor "
      "layout is the robot file's airframe), wheel mode (COM height, rolling resistance) and the servo time constant");
  auto log_path = std::make_shared<std::string>();
  auto out_path = std::make_shared<std::string>();
  auto png_path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto robot_opts = std::make_shared<RobotOptions>();
  fit->add_option("--log", *log_path, "A .ulg file or a flight-log CSV (docs/formats.md)")->required();
  auto columns = std::make_shared<std::string>();
  fit->add_option("--columns", *columns,
                  "A column mapping (YAML; docs/sysid.md, sysid/examples/other_tool_columns.yaml): read another "
                  "tool's CSV, its columns renamed and converted (unit, frame, scale, offset)");
  fit->add_option("--png", *png_path, "Draw measured against predicted specific force and angular acceleration");
  robot_opts->AddTo(fit);
  fit->add_option("--out", *out_path, "Fitted robot file to write (YAML)")->required();
  fit->add_flag("--json", *json, "Print the result as one JSON object");
  auto payloads = std::make_shared<std::vector<std::string>>();
  fit->add_option("--payload-change", *payloads,
                  "T_S:KG: KG picked up (negative: dropped) at T_S s after the log's start; repeatable. With one, "
                  "the mass (before the first change) is estimated");
  auto rotor_drag = std::make_shared<bool>(false);
  fit->add_flag("--rotor-drag", *rotor_drag,
                "Also estimate the rotor drag (rotors.rotor_drag_n_s_m, rotors.rotor_drag_moment_n_s: the in-plane "
                "force and flapping moment of rotors moving edgewise); needs the velocity in the log");
  auto window = std::make_shared<std::string>();
  fit->add_option("--window", *window,
                  "T0:T1: fit only the part of the log from T0 to T1 s (the log's time: a ULog's from its start, a "
                  "CSV's t_s column); the in-air detection still reads the whole log");
  fit->callback([log_path, columns, out_path, png_path, json, robot_opts, payloads, window, rotor_drag] {
    sysid::RobotFitOptions options;
    options.aerial.fit_rotor_drag = *rotor_drag;
    if (!window->empty()) ParseWindow(*window, &options.aerial.phases);
    for (const std::string& text : *payloads) {
      const std::size_t colon = text.find(':');
      sysid::PayloadChange change;
      std::size_t used_t = 0, used_m = 0;
      bool ok = colon != std::string::npos;
      try {
        if (ok) {
          change.t_s = std::stod(text.substr(0, colon), &used_t);
          change.mass_kg = std::stod(text.substr(colon + 1), &used_m);
          ok = used_t == colon && used_m == text.size() - colon - 1 && std::isfinite(change.t_s) &&
               std::isfinite(change.mass_kg) && change.t_s >= 0;
        }
      } catch (const std::exception&) {
        ok = false;
      }
      if (!ok) {
        throw CommandError(kExitBadInput, "--payload-change '" + text + "': expected T_S:KG with T_S >= 0 (e.g. 12.5:0.3)");
      }
      options.aerial.payload_changes.push_back(change);
    }
    Fit(*log_path, *columns, *robot_opts, *out_path, *png_path, *json, options);
  });
}

void AddLogCommand(CLI::App& app) {
  auto* log_cmd = app.add_subcommand("log", "Summarise a flight log (PX4 ULog or flight-log CSV), export a topic");
  log_cmd->require_subcommand(1);

  auto* info = log_cmd->add_subcommand(
      "info", "Duration, topics with instance, count and rate, parameters, dropouts, logged strings");
  auto info_file = std::make_shared<std::string>();
  auto info_json = std::make_shared<bool>(false);
  auto info_params = std::make_shared<bool>(false);
  info->add_option("file", *info_file, "A .ulg file or a flight-log CSV (docs/formats.md)")->required();
  info->add_flag("--json", *info_json, "Print the summary as one JSON object");
  info->add_flag("--parameters", *info_params, "List every parameter's initial value");
  auto info_columns = std::make_shared<std::string>();
  info->add_option("--columns", *info_columns, "A column mapping (YAML) to read another tool's CSV (as capsule fit)");
  info->callback([info_file, info_json, info_params, info_columns] {
    CheckColumnsForCsv(*info_file, *info_columns);
    if (IsUlogFile(*info_file)) {
      UlogInfo(*info_file, sysid::ReadUlogFile(*info_file), *info_json, *info_params);
    } else {
      CsvInfo(*info_file, *info_columns, *info_json);
    }
  });

  auto* exp = log_cmd->add_subcommand("export", "Write one ULog topic's fields as CSV (one row per sample)");
  auto exp_file = std::make_shared<std::string>();
  auto exp_topic = std::make_shared<std::string>();
  auto exp_instance = std::make_shared<int>(0);
  auto exp_out = std::make_shared<std::string>();
  auto exp_json = std::make_shared<bool>(false);
  exp->add_option("file", *exp_file, "A .ulg file")->required();
  exp->add_option("--topic", *exp_topic, "Topic name, e.g. sensor_combined")->required();
  exp->add_option("--instance", *exp_instance, "Topic instance (multi_id)")->capture_default_str();
  exp->add_option("--out", *exp_out, "CSV file to write")->required();
  exp->add_flag("--json", *exp_json, "Print the summary as one JSON object");
  exp->callback([exp_file, exp_topic, exp_instance, exp_out, exp_json] {
    Export(*exp_file, *exp_topic, *exp_instance, *exp_out, *exp_json);
  });
}

}  // namespace
CAPSULE_REGISTER_COMMAND(AddLogCommand, 70);
CAPSULE_REGISTER_COMMAND(AddFitCommand, 71);
}  // namespace capsule::apps
