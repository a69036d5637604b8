#include "capsule/sysid/flight_phases.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "capsule/formats/enum_names.h"
#include "capsule/robot/robot.h"

namespace capsule::sysid {
namespace {

// Votes and thresholds (the header has their reasons).
constexpr double kIdleWeightShare = 0.25;  // T / c below this share of the weight: idle
constexpr double kAirRatio = 1.12;         // rho / rho_air below: the thrust carries the robot
constexpr double kContactRatio = 1.2;      // above: the ground carries more than a sixth
constexpr double kPlateauPercentile = 0.2;
constexpr double kSmoothing_s = 0.1;
constexpr double kHeightAboveGround_m = 0.2;
constexpr double kStillHeight_m = 0.05, kStillSpeed_mps = 0.1;  // at the ground level, not moving up or down
constexpr double kIdleVote = -4.0, kThrustVote = 2.0, kHeightVote = 1.5, kDetectorVote = 1.0;

// Centred moving average over 2 h + 1 points (fewer at the ends).
std::vector<double> MovingAverage(const std::vector<double>& x, std::size_t h) {
  std::vector<double> prefix(x.size() + 1, 0.0);
  for (std::size_t k = 0; k < x.size(); ++k) prefix[k + 1] = prefix[k] + x[k];
  std::vector<double> out(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const std::size_t lo = k >= h ? k - h : 0, hi = std::min(x.size(), k + h + 1);
    out[k] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

double Percentile(std::vector<double> v, double p) {
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

// What the votes read, per grid point.
struct VoteInputs {
  std::vector<double> rho;     // m |f| / T, smoothed
  std::vector<double> thrust;  // T, N (the prior's)
  double weight_n = 0.0;
};

// c, the prior's thrust scale error: 1 / (the 20th percentile of rho with the rotors on),
// by three fixed-point steps from c = 1.
double ThrustScale(const VoteInputs& in, const std::vector<bool>& valid) {
  double c = 1.0;
  for (int step = 0; step < 3; ++step) {
    std::vector<double> on;
    for (std::size_t k = 0; k < in.rho.size(); ++k) {
      if (valid[k] && in.thrust[k] / c >= kIdleWeightShare * in.weight_n && std::isfinite(in.rho[k])) {
        on.push_back(in.rho[k]);
      }
    }
    if (on.empty()) return c;
    c = 1.0 / Percentile(on, kPlateauPercentile);
  }
  return c;
}

// The sum of the votes at each grid point (positive: air).
std::vector<double> VoteSums(const AlignedLog& a, const VoteInputs& in, double c, std::string* votes) {
  const std::size_t n = a.t_s.size();
  std::vector<double> sum(n, 0.0);
  const std::vector<bool>* mode_valid = a.AuxiliaryValid(&LogSeries::mode);
  const std::vector<bool>* position_valid = a.AuxiliaryValid(&LogSeries::position_m);
  const bool has_mode = !a.series.mode.empty() && mode_valid != nullptr;
  const bool has_position = !a.series.position_m.empty() && position_valid != nullptr;
  const bool has_velocity = !a.series.velocity_mps.empty();
  std::ostringstream os;
  os.precision(3);
  os << "rotors idle and thrust against the accelerometer (prior thrust scale " << c << ")";
  if (has_position) os << ", height above the ground and vertical motion";
  if (has_mode) os << ", land detector / mode";
  *votes = os.str();
  double ground_z = std::nan("");
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    const bool idle = in.thrust[k] / c < kIdleWeightShare * in.weight_n;
    if (idle) {
      sum[k] += kIdleVote;
    } else {
      const double ratio = in.rho[k] * c;  // rho / rho_air
      if (ratio < kAirRatio) sum[k] += kThrustVote;
      if (ratio > kContactRatio) sum[k] -= kThrustVote;
    }
    if (has_position && (*position_valid)[k]) {
      const double z = a.series.position_m.values(kk, 2);
      if (idle) ground_z = z;
      if (std::isfinite(ground_z) && z - ground_z > kHeightAboveGround_m) sum[k] += kHeightVote;
      // Still at the ground level: the thrust near the weight has not lifted it yet.
      const bool still = !has_velocity || std::abs(a.series.velocity_mps.values(kk, 2)) < kStillSpeed_mps;
      if (std::isfinite(ground_z) && std::abs(z - ground_z) < kStillHeight_m && still) sum[k] -= kHeightVote;
    }
    if (has_mode && (*mode_valid)[k]) {
      const formats::Mode m = static_cast<formats::Mode>(static_cast<int>(a.series.mode.values(kk, 0)));
      if (m == formats::Mode::kAir) sum[k] += kDetectorVote;
      if (m == formats::Mode::kWheel || m == formats::Mode::kTransition) sum[k] -= kDetectorVote;
    }
  }
  return sum;
}

// Runs of equal values in `state` shorter than `hold` points (not the first) take the
// state before them: the hysteresis, with the switch at the start of the lasting run.
void Debounce(std::vector<char>* state, std::size_t hold) {
  std::vector<char>& s = *state;
  std::size_t start = 0;
  while (start < s.size()) {
    std::size_t end = start;
    while (end < s.size() && s[end] == s[start]) ++end;
    if (start > 0 && end - start < hold) {
      std::fill(s.begin() + static_cast<std::ptrdiff_t>(start), s.begin() + static_cast<std::ptrdiff_t>(end),
                s[start - 1]);
      // The run joined the one before; look again from the start of that one.
      while (start > 0 && s[start - 1] == s[start]) --start;
      continue;
    }
    start = end;
  }
}

// Applies `f` to every run [b, e) of phase `p`.
template <class F>
void ForEachRun(const std::vector<FlightPhase>& phase, FlightPhase p, F f) {
  std::size_t k = 0;
  while (k < phase.size()) {
    if (phase[k] != p) {
      ++k;
      continue;
    }
    std::size_t e = k;
    while (e < phase.size() && phase[e] == p) ++e;
    f(k, e);
    k = e;
  }
}

}  // namespace

constexpr formats::EnumNames<FlightPhase, 4> kFlightPhaseNames{{
    {FlightPhase::kAir, "air"}, {FlightPhase::kGround, "ground"}, {FlightPhase::kContact, "contact"},
    {FlightPhase::kExcluded, "excluded"}}};

std::string_view FlightPhaseName(FlightPhase phase) { return formats::NameOf(kFlightPhaseNames, phase, "excluded"); }

std::string FlightPhases::Summary() const {
  std::ostringstream os;
  os.precision(4);
  std::size_t air_spans = 0;
  std::ostringstream air;
  air.precision(4);
  for (const PhaseSpan& s : spans) {
    if (s.phase != FlightPhase::kAir) continue;
    air << (air_spans++ ? ", " : "") << s.begin_s << "-" << s.end_s << " s";
  }
  os << "air " << seconds[0] << " s (" << air_spans << (air_spans == 1 ? " span" : " spans")
     << (air_spans ? ": " + air.str() : std::string()) << "), contact " << seconds[2] << " s, ground " << seconds[1]
     << " s, excluded " << seconds[3] << " s; votes: " << votes;
  return os.str();
}

FlightPhases DetectFlightPhases(const AlignedLog& a, const std::vector<double>& thrust_n, double mass_kg,
                                const PhaseOptions& o) {
  const std::size_t n = a.t_s.size();
  if (thrust_n.size() != n) throw std::invalid_argument("flight phases: one thrust a grid point is needed");
  if (a.series.accel_mps2.empty()) throw std::invalid_argument(a.series.source + ": flight phases need accel_mps2");
  if (!(o.hold_s >= 0 && o.margin_s >= 0 && o.min_air_s >= 0) || !(o.window_end_s > o.window_begin_s)) {
    throw std::invalid_argument("flight phases: hold, margin and minimum air time must be >= 0, the window T0 < T1");
  }
  if (!(mass_kg > 0)) throw std::invalid_argument("flight phases: the mass must be positive");
  const double dt = n > 1 ? a.t_s[1] - a.t_s[0] : 1.0;
  FlightPhases out;
  VoteInputs in;
  in.weight_n = mass_kg * robot::kGravity;
  in.thrust = thrust_n;
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) f[k] = a.series.accel_mps2.values.row(static_cast<Eigen::Index>(k)).norm();
  const std::size_t h = static_cast<std::size_t>(std::lround(0.5 * kSmoothing_s / dt));
  const std::vector<double> f_mean = MovingAverage(f, h), t_mean = MovingAverage(thrust_n, h);
  in.rho.resize(n);
  for (std::size_t k = 0; k < n; ++k) in.rho[k] = t_mean[k] > 0 ? mass_kg * f_mean[k] / t_mean[k] : HUGE_VAL;
  const double c = ThrustScale(in, a.valid);
  out.thrust_scale = c;
  const std::vector<double> votes = VoteSums(a, in, c, &out.votes);

  // Air or not, with the hysteresis; a dropout keeps the state before it.
  std::vector<char> air(n, 0);
  for (std::size_t k = 0; k < n; ++k) air[k] = a.valid[k] ? votes[k] > 0 : (k > 0 ? air[k - 1] : 0);
  Debounce(&air, static_cast<std::size_t>(std::ceil(o.hold_s / dt)));
  out.phase.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const bool idle = thrust_n[k] / c < kIdleWeightShare * in.weight_n;
    out.phase[k] = air[k] ? FlightPhase::kAir : idle ? FlightPhase::kGround : FlightPhase::kContact;
  }
  // The ends of every air span are transients; then the window and the dropouts.
  const std::size_t margin = static_cast<std::size_t>(std::ceil(o.margin_s / dt));
  ForEachRun(out.phase, FlightPhase::kAir, [&](std::size_t b, std::size_t e) {
    const std::size_t keep_b = std::min(e, b == 0 ? 0 : b + margin), keep_e = e == n ? n : (e > margin ? e - margin : 0);
    for (std::size_t k = b; k < e; ++k) {
      if (k < keep_b || k >= keep_e) out.phase[k] = FlightPhase::kExcluded;
    }
  });
  for (std::size_t k = 0; k < n; ++k) {
    if (!a.valid[k] || a.t_s[k] < o.window_begin_s || a.t_s[k] > o.window_end_s) out.phase[k] = FlightPhase::kExcluded;
  }
  const std::size_t min_air = static_cast<std::size_t>(std::ceil(o.min_air_s / dt));
  ForEachRun(out.phase, FlightPhase::kAir, [&](std::size_t b, std::size_t e) {
    if (e - b < min_air) std::fill(out.phase.begin() + static_cast<std::ptrdiff_t>(b),
                                   out.phase.begin() + static_cast<std::ptrdiff_t>(e), FlightPhase::kExcluded);
  });
  for (std::size_t k = 0; k < n;) {
    std::size_t e = k;
    while (e < n && out.phase[e] == out.phase[k]) ++e;
    out.spans.push_back({out.phase[k], a.t_s[k], a.t_s[e - 1]});
    out.seconds[static_cast<int>(out.phase[k])] += static_cast<double>(e - k) * dt;
    k = e;
  }
  return out;
}

}  // namespace capsule::sysid
