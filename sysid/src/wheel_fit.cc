#include "capsule/sysid/wheel_fit.h"

#include "capsule/sysid/multirotor.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "capsule/dynamics/math.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot_file.h"

namespace capsule::sysid {
namespace {

constexpr const char* kHeightKey = "geometry.rotor_height_m";
constexpr const char* kRollingKey = "wheels.rolling_resistance";
constexpr double kMaxRelativeSigma = 0.3;
constexpr double kSpeedScale = 0.01;  // m/s, of wheel_model.h's tanh
constexpr double kMinSlopeRun_m = 0.05;  // a window's slope needs this much travel along the heading
constexpr double kFlatRise_m = 0.002;   // below it, with less travel, the window is flat
constexpr double kMaxGrade = 2.0;       // dz / dh clamped to it (63 deg)

// One sample of a window: what the momentum and the right-hand side need.
struct WheelSample {
  double pitch;       // delta, rad
  double pitch_rate;  // delta_dot, rad/s
  double speed;       // s_dot, m/s
  // The COM's position in W (m) and R_WB's first and third columns: the axle is at
  // com - R_WB (c_x, 0, -rotor_height_m). heading_x, heading_y: the heading in W.
  double com_x, com_y, com_z;
  double r00, r10, r20, r02, r12, r22;
  double heading_x, heading_y;
};

// The robot values the fit holds.
struct WheelConstants {
  double mass_kg, wheel_mass_kg, wheel_inertia_kg_m2, pitch_inertia_kg_m2, com_x_m, wheel_radius_m, gravity;
};

// M_b, l, delta_0, I_b from H as dynamics::WheelParamsFromRobot computes them.
template <class T>
void SplitBody(const WheelConstants& c, const T& rotor_height, T* body_mass, T* l, T* delta_0, T* body_inertia) {
  using std::atan2;
  using std::sqrt;
  const double M_b = c.mass_kg - 2 * c.wheel_mass_kg;
  const T h = -rotor_height;
  const T cx(c.com_x_m);
  const double scale = c.mass_kg / M_b;
  const T offset2 = cx * cx + h * h;
  const T offset = sqrt(offset2);
  *body_mass = T(M_b);
  *l = scale * offset;
  *delta_0 = atan2(cx, h);
  const T body_shift = (scale - 1) * offset;
  *body_inertia = T(c.pitch_inertia_kg_m2 - 2 * c.wheel_inertia_kg_m2) - 2 * c.wheel_mass_kg * offset2 -
                  M_b * body_shift * body_shift;
}

struct WindowResidual {
  WindowResidual(const std::vector<WheelSample>* samples, std::size_t begin, std::size_t end, double dt,
                 const WheelConstants* c, std::array<double, 2> prior, std::array<double, 2> scale, double sigma,
                 double slope_rad)
      : s_(samples), begin_(begin), end_(end), dt_(dt), c_(c), prior_(prior), scale_(scale), sigma_(sigma),
        beta_(slope_rad) {}

  template <class T>
  bool operator()(const T* z_height, const T* z_rolling, T* r) const {
    using std::cos;
    using std::sin;
    using std::tanh;
    const T H = T(prior_[0]) + T(scale_[0]) * z_height[0];
    const T C = T(prior_[1]) + T(scale_[1]) * z_rolling[0];
    T M_b, l, delta_0, I_b;
    SplitBody(*c_, H, &M_b, &l, &delta_0, &I_b);
    const double rw = c_->wheel_radius_m, g = c_->gravity;
    const T m11 = T(c_->mass_kg + 2 * c_->wheel_inertia_kg_m2 / (rw * rw));
    const T ml = M_b * l;
    const T m22 = I_b + ml * l;
    const double sb = std::sin(beta_), cb = std::cos(beta_);
    auto momentum = [&](const WheelSample& s) {
      const T m12 = ml * cos(T(s.pitch + beta_) + delta_0);
      return (m11 + m12 / rw) * s.speed + (m12 + m22 / rw) * s.pitch_rate;
    };
    auto rhs = [&](const WheelSample& s) {
      return -C * (c_->mass_kg * g * cb) * tanh(T(s.speed / kSpeedScale)) - T(c_->mass_kg * g * sb) +
             ml * (g * sin(T(s.pitch) + delta_0) - sin(T(s.pitch + beta_) + delta_0) * (s.speed * s.pitch_rate)) / rw;
    };
    const std::vector<WheelSample>& v = *s_;
    T integral(0.0);
    T prev = rhs(v[begin_]);
    for (std::size_t k = begin_ + 1; k <= end_; ++k) {
      const T next = rhs(v[k]);
      integral += 0.5 * dt_ * (prev + next);
      prev = next;
    }
    r[0] = (momentum(v[end_]) - momentum(v[begin_]) - integral) / sigma_;
    return true;
  }

  const std::vector<WheelSample>* s_;
  std::size_t begin_, end_;
  double dt_;
  const WheelConstants* c_;
  std::array<double, 2> prior_, scale_;
  double sigma_;
  double beta_;  // the window's slope along the heading, uphill positive
};

void Require(const LogSeries& log, const TimeSeries& s, const char* name, int dims) {
  if (s.empty()) throw std::invalid_argument(log.source + ": the wheel fit needs " + name + ", which the log lacks");
  if (s.dims() < dims) {
    throw std::invalid_argument(log.source + ": the wheel fit needs " + std::to_string(dims) + " columns of " + name +
                                "; the log has " + std::to_string(s.dims()));
  }
}

// The log on the fit's grid, as the windows read it.
struct WheelLog {
  std::vector<WheelSample> samples;  // every grid point
  std::vector<char> usable;          // wheel mode, valid, rotors off for settle_s
  double dt = 0.0;
  bool has_position = false;
  double gyro_pitch_bias_rad_s = 0.0;  // taken out of pitch_rate and speed
};

using Span = std::pair<std::size_t, std::size_t>;  // first and last grid point

AlignedLog AlignForWheelFit(const LogSeries& log, const robot::Robot& prior, const WheelFitOptions& options) {
  if (!(options.rate_hz > 0) || !(options.window_s > 0) || !(options.settle_s >= 0)) {
    throw std::invalid_argument("wheel fit: rate_hz and window_s must be > 0, settle_s >= 0");
  }
  Require(log, log.mode, "mode", 1);
  Require(log, log.gyro_rad_s, "gyro_rad_s", 3);
  Require(log, log.attitude_wxyz, "attitude_wxyz", 4);
  Require(log, log.servo_rate_rad_s, "servo_rate_rad_s (the servos' speed readings)", 2);
  LogSeries used = SelectSignals(log, {&LogSeries::mode, &LogSeries::gyro_rad_s, &LogSeries::attitude_wxyz,
                                       &LogSeries::servo_rate_rad_s, &LogSeries::position_m});
  // The rotors' commands as the airframe maps the log's outputs (rotors off: all u = 0).
  if (!log.motor_cmd.empty()) used.motor_cmd = RotorCommands(log, AirframeOf(prior));
  return AlignLog(used, FitAlignment(options.rate_hz));
}

std::vector<char> UsableSamples(const AlignedLog& a, const WheelFitOptions& options) {
  const std::size_t n = a.t_s.size();
  std::vector<char> usable(n, 0);
  const std::size_t settle = static_cast<std::size_t>(std::ceil(options.settle_s * options.rate_hz));
  std::size_t quiet = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    bool rotors_off = true;
    for (int i = 0; i < a.series.motor_cmd.dims(); ++i) rotors_off = rotors_off && a.series.motor_cmd.values(kk, i) == 0.0;
    const bool wheel = InMode(a, k, formats::Mode::kWheel);
    quiet = (wheel && rotors_off) ? quiet + 1 : 0;
    usable[k] = quiet > settle;
  }
  return usable;
}

// The gyro's pitch-rate bias: over every run of usable samples, the gyro's integral less
// the attitude's change of pitch, divided by the runs' time (rad/s; 0 without usable
// runs). Zero roll: the gyro's y is the pitch rate. Left in, r b would enter s_dot and b
// the term M_b l sin(delta' + beta) s_dot delta_dot / r, which on a slope (delta' + beta
// the lean that holds the robot there) integrates to M_b l sin(delta' + beta) b ds / r per
// window: a force that follows the direction of rolling, as the rolling resistance does.
double GyroPitchBias(const WheelLog& d) {
  double integral = 0.0, time = 0.0;
  const std::size_t n = d.samples.size();
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (!d.usable[k] || !d.usable[k + 1]) continue;
    const WheelSample& s0 = d.samples[k];
    const WheelSample& s1 = d.samples[k + 1];
    integral += 0.5 * d.dt * (s0.pitch_rate + s1.pitch_rate) - (s1.pitch - s0.pitch);
    time += d.dt;
  }
  return time > 0 ? integral / time : 0.0;
}

WheelLog ReadWheelLog(const AlignedLog& a, const WheelFitOptions& options, double wheel_radius_m, bool has_position) {
  WheelLog d;
  d.usable = UsableSamples(a, options);
  d.dt = 1.0 / options.rate_hz;
  d.has_position = has_position;
  const std::size_t n = a.t_s.size();
  d.samples.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    const dynamics::Vec4<double> q = a.series.attitude_wxyz.values.row(kk).transpose();
    WheelSample& s = d.samples[k];
    s.pitch = dynamics::YawPitchRollFromQuaternion(q)[1];
    s.pitch_rate = a.series.gyro_rad_s.values(kk, 1);
    s.com_x = s.com_y = s.com_z = 0.0;
    s.r00 = s.r10 = s.r20 = s.r02 = s.r12 = s.r22 = 0.0;
    const double yaw = dynamics::YawPitchRollFromQuaternion(q)[0];
    s.heading_x = std::cos(yaw);
    s.heading_y = std::sin(yaw);
    if (has_position) {
      const dynamics::Mat3<double> R = dynamics::RotationFromQuaternion<double>(q);
      s.com_x = a.series.position_m.values(kk, 0);
      s.com_y = a.series.position_m.values(kk, 1);
      s.com_z = a.series.position_m.values(kk, 2);
      s.r00 = R(0, 0);
      s.r10 = R(1, 0);
      s.r20 = R(2, 0);
      s.r02 = R(0, 2);
      s.r12 = R(1, 2);
      s.r22 = R(2, 2);
    }
  }
  d.gyro_pitch_bias_rad_s = GyroPitchBias(d);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    WheelSample& s = d.samples[k];
    s.pitch_rate -= d.gyro_pitch_bias_rad_s;
    s.speed = wheel_radius_m *
              (0.5 * (a.series.servo_rate_rad_s.values(kk, 0) + a.series.servo_rate_rad_s.values(kk, 1)) + s.pitch_rate);
  }
  return d;
}

// Disjoint windows of `width` steps over usable samples, one grid point between neighbours.
std::vector<Span> CutWindows(const std::vector<char>& usable, std::size_t width) {
  const std::size_t n = usable.size();
  std::vector<Span> windows;
  for (std::size_t k = 0; k + width < n;) {
    bool ok = true;
    std::size_t bad = k;
    for (std::size_t j = k; j <= k + width; ++j) {
      if (!usable[j]) {
        ok = false;
        bad = j;
      }
    }
    if (ok) {
      windows.emplace_back(k, k + width);
      k += width + 1;
    } else {
      k = bad + 1;
    }
  }
  return windows;
}

// The axle midpoint in W from the logged COM position and attitude, placed with
// rotor_height_m (the COM at (c_x, 0, -rotor_height_m) in B from it), m.
struct AxlePlacement {
  double com_x_m, rotor_height_m;
  dynamics::Vec3<double> operator()(const WheelSample& w) const {
    return {w.com_x - w.r00 * com_x_m + w.r02 * rotor_height_m, w.com_y - w.r10 * com_x_m + w.r12 * rotor_height_m,
            w.com_z - w.r20 * com_x_m + w.r22 * rotor_height_m};
  }
};

// The axle's horizontal travel along the heading over [b, e], m: the sum of its steps in
// the logged position projected on the heading (positive forward): the rise and the run
// from the one signal (s_dot would bring the servo readings' errors into the slope).
double Travel(const WheelLog& d, const AxlePlacement& axle, std::size_t b, std::size_t e) {
  double dh = 0.0;
  dynamics::Vec3<double> p = axle(d.samples[b]);
  for (std::size_t k = b; k < e; ++k) {
    const WheelSample& s0 = d.samples[k];
    const WheelSample& s1 = d.samples[k + 1];
    const dynamics::Vec3<double> q = axle(s1);
    dh += 0.5 * ((q[0] - p[0]) * (s0.heading_x + s1.heading_x) + (q[1] - p[1]) * (s0.heading_y + s1.heading_y));
    p = q;
  }
  return dh;
}

// The span a window's slope is taken over: the window, widened by a window's width each
// side (within usable samples, up to 2 s) until the axle has travelled kMinSlopeRun_m
// along the heading. *dh: that travel.
Span SlopeSpan(const WheelLog& d, const AxlePlacement& axle, const Span& window, double* dh) {
  const auto [b0, e0] = window;
  const std::size_t n = d.usable.size();
  std::size_t b = b0, e = e0;
  *dh = Travel(d, axle, b, e);
  const std::size_t max_widen = static_cast<std::size_t>(std::lround(2.0 / d.dt));
  while (std::abs(*dh) < kMinSlopeRun_m && e - b < max_widen) {
    const std::size_t step = e0 - b0;
    bool grew = false;
    if (b >= step && d.usable[b - step]) {
      std::size_t nb = b - step;
      bool ok = true;
      for (std::size_t k = nb; k < b; ++k) ok = ok && d.usable[k];
      if (ok) {
        b = nb;
        grew = true;
      }
    }
    if (e + step < n) {
      bool ok = true;
      for (std::size_t k = e + 1; k <= e + step; ++k) ok = ok && d.usable[k];
      if (ok) {
        e += step;
        grew = true;
      }
    }
    if (!grew) break;
    *dh = Travel(d, axle, b, e);
  }
  return {b, e};
}

// The windows with their slopes, the axle placed with rotor_height_m.
struct PlacedWindows {
  std::vector<Span> windows;
  std::vector<double> slopes;  // beta of each window, rad
  std::size_t unknown_slope = 0;  // left out: rising without travelling far
  double max_slope = 0.0;
};

// Each window's slope from the axle's rise over its travel along the heading,
// tan(beta) = dz / dh (beta constant within it); a window that rises without travelling
// far is left out.
PlacedWindows PlaceWindows(const WheelLog& d, const std::vector<Span>& all_windows, double com_x_m,
                           double rotor_height_m) {
  const AxlePlacement axle{com_x_m, rotor_height_m};
  PlacedWindows out;
  if (!d.has_position) {  // flat ground assumed
    out.windows = all_windows;
    out.slopes.assign(all_windows.size(), 0.0);
    return out;
  }
  for (const Span& window : all_windows) {
    double dh = 0.0;
    const auto [b, e] = SlopeSpan(d, axle, window, &dh);
    const double dz = axle(d.samples[e])[2] - axle(d.samples[b])[2];
    double beta = 0.0;
    if (std::abs(dh) >= kMinSlopeRun_m) {
      beta = std::atan(std::clamp(dz / dh, -kMaxGrade, kMaxGrade));
    } else if (std::abs(dz) > kFlatRise_m) {
      ++out.unknown_slope;
      continue;
    }
    out.windows.push_back(window);
    out.slopes.push_back(beta);
    out.max_slope = std::max(out.max_slope, std::abs(beta));
  }
  return out;
}

// The unknowns H and C_rr, normalised: value_j = prior_j + scale_j z_j.
struct WheelUnknowns {
  std::array<double, 2> prior{}, scale{};
  std::array<double, 2> z = {0.0, 0.0};
  std::array<bool, 2> free = {true, true};
  std::array<double, 2> var = {0.0, 0.0};  // of z, times the residual variance
  double Value(int j) const { return prior[j] + scale[j] * z[j]; }
};

// RMS of r_w (sigma 1) over the windows at the normalised unknowns z.
double MomentumRms(const WheelLog& d, const PlacedWindows& placed, const WheelConstants& c, const WheelUnknowns& u,
                   const std::array<double, 2>& z) {
  double sum = 0.0;
  for (std::size_t i = 0; i < placed.windows.size(); ++i) {
    const auto [b, e] = placed.windows[i];
    WindowResidual w(&d.samples, b, e, d.dt, &c, u.prior, u.scale, 1.0, placed.slopes[i]);
    double r = 0.0;
    w(&z[0], &z[1], &r);
    sum += r * r;
  }
  return std::sqrt(sum / static_cast<double>(placed.windows.size()));
}

// One Ceres solve over the windows, then 1-sigma of the free unknowns, (J^T J)^-1 times
// the residual variance s^2 = 2 C / (n - p). An unknown without a covariance or with a
// sigma over kMaxRelativeSigma is held at its prior; returns whether any was.
bool SolveAndHold(const WheelLog& d, const PlacedWindows& placed, const WheelConstants& c, double sigma,
                  int max_iterations, WheelUnknowns* u, ceres::Solver::Summary* solver_summary) {
  std::array<double, 2>& z = u->z;
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::HuberLoss loss(3.0);
  for (std::size_t i = 0; i < placed.windows.size(); ++i) {
    const auto [b, e] = placed.windows[i];
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<WindowResidual, 1, 1, 1>(new WindowResidual(
                                 &d.samples, b, e, d.dt, &c, u->prior, u->scale, sigma, placed.slopes[i])),
                             &loss, &z[0], &z[1]);
  }
  for (int j = 0; j < 2; ++j) {
    if (!u->free[j]) {
      z[j] = 0.0;
      problem.SetParameterBlockConstant(&z[j]);
    }
  }
  // The COM stays above the axle (h > 0 keeps l > 0), the resistance non-negative.
  if (u->free[0]) problem.SetParameterUpperBound(&z[0], 0, (-1e-3 - u->prior[0]) / u->scale[0]);
  if (u->free[1]) problem.SetParameterLowerBound(&z[1], 0, -u->prior[1] / u->scale[1]);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solve(so, &problem, solver_summary);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (int j = 0; j < 2; ++j) {
    if (u->free[j]) blocks.emplace_back(&z[j], &z[j]);
  }
  if (blocks.empty()) return false;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance cov(co);
  const bool cov_ok = cov.Compute(blocks, &problem);
  const double dof = static_cast<double>(placed.windows.size()) - static_cast<double>(blocks.size());
  const double s2 = dof > 0 ? 2.0 * solver_summary->final_cost / dof : 0.0;
  bool changed = false;
  for (int j = 0; j < 2; ++j) {
    if (!u->free[j]) continue;
    double v = 0.0;
    if (cov_ok) cov.GetCovarianceBlock(&z[j], &z[j], &v);
    u->var[j] = v * s2;
    const double value = u->Value(j);
    const double sd = u->scale[j] * std::sqrt(std::max(u->var[j], 0.0));
    if (!cov_ok || !(sd < kMaxRelativeSigma * std::max(std::abs(value), 0.1 * u->scale[j]))) {
      u->free[j] = false;
      changed = true;
    }
  }
  return changed;
}

const char* KeyOf(int j) { return j == 0 ? kHeightKey : kRollingKey; }

std::string SlopeNote(const WheelLog& d, const PlacedWindows& placed) {
  if (!d.has_position) return "no position in the log: flat ground assumed";
  return "slopes from the axle's rise, up to " + std::to_string(placed.max_slope * 180 / M_PI).substr(0, 4) + " deg" +
         (placed.unknown_slope ? ", " + std::to_string(placed.unknown_slope) + " windows rising without rolling left out"
                               : "");
}

}  // namespace

WheelFitResult FitWheel(const LogSeries& log, const robot::Robot& prior, const WheelFitOptions& options) {
  const AlignedLog a = AlignForWheelFit(log, prior, options);
  const bool has_position = !log.position_m.empty() && log.position_m.dims() >= 3;
  const double r_wheel = prior.geometry.wheel_radius_m;
  const WheelLog d = ReadWheelLog(a, options, r_wheel, has_position);
  const std::size_t width =
      std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(options.window_s * options.rate_hz)));
  const std::vector<Span> all_windows = CutWindows(d.usable, width);
  const double cx = prior.geometry.com_offset_x_m;
  PlacedWindows placed = PlaceWindows(d, all_windows, cx, prior.geometry.rotor_height_m);

  WheelFitResult result;
  result.fitted = prior;
  result.windows = placed.windows.size();
  result.wheel_time_s = static_cast<double>(placed.windows.size() * width) * d.dt;
  WheelUnknowns u;
  u.prior = {prior.geometry.rotor_height_m, prior.wheels.rolling_resistance};
  u.scale = {std::max(std::abs(u.prior[0]), 0.01), std::max(u.prior[1], 0.005)};
  std::ostringstream summary;
  if (result.wheel_time_s < options.min_wheel_time_s) {
    summary << log.source << ": " << result.wheel_time_s << " s of wheel-mode windows (mode wheel, rotors off for "
            << options.settle_s << " s, no gaps); the wheel fit needs at least " << options.min_wheel_time_s << " s";
    result.summary = summary.str();
    for (int j = 0; j < 2; ++j) {
      result.parameters.push_back({KeyOf(j), u.prior[j], u.prior[j], 0.0, false, result.summary});
    }
    return result;
  }
  const WheelConstants c{prior.body.mass_kg,          prior.wheels.mass_kg, prior.wheels.inertia_kg_m2,
                         prior.body.inertia_kg_m2[1], cx,                   r_wheel,
                         robot::kGravity};
  // The residual RMS at the prior normalises the residuals (the Huber width is in it).
  result.prior_rms_n_s = MomentumRms(d, placed, c, u, {0.0, 0.0});
  const double sigma = std::max(result.prior_rms_n_s, 1e-9);

  ceres::Solver::Summary solver_summary;
  // With positions, a second round places the axle with the estimated H for the slopes.
  for (int round = 0; round < (has_position ? 2 : 1); ++round) {
    if (round == 1) {
      if (!u.free[0]) break;
      placed = PlaceWindows(d, all_windows, cx, u.Value(0));
    }
    for (int pass = 0; pass < 3; ++pass) {
      if (!SolveAndHold(d, placed, c, sigma, options.max_iterations, &u, &solver_summary)) break;
    }
  }
  result.windows = placed.windows.size();
  result.wheel_time_s = static_cast<double>(placed.windows.size() * width) * d.dt;
  result.status = solver_summary.termination_type == ceres::CONVERGENCE ? FitStatus::kConverged : FitStatus::kNotConverged;
  for (int j = 0; j < 2; ++j) {
    FitParameter p;
    p.key = KeyOf(j);
    p.prior = u.prior[j];
    p.identifiable = u.free[j];
    p.estimate = u.free[j] ? u.Value(j) : u.prior[j];
    p.sigma = u.free[j] ? u.scale[j] * std::sqrt(std::max(u.var[j], 0.0)) : 0.0;
    if (u.free[j]) robot::SetParameter(result.fitted, p.key, p.estimate);
    result.parameters.push_back(p);
  }
  result.fitted_rms_n_s = MomentumRms(d, placed, c, u, {u.free[0] ? u.z[0] : 0.0, u.free[1] ? u.z[1] : 0.0});
  summary << "wheel fit on " << placed.windows.size() << " windows of " << width * d.dt << " s ("
          << result.wheel_time_s << " s in wheel mode, rotors off), momentum residual RMS " << result.prior_rms_n_s
          << " -> " << result.fitted_rms_n_s << " N s; " << SlopeNote(d, placed) << ": " << solver_summary.BriefReport();
  result.summary = summary.str();
  return result;
}

}  // namespace capsule::sysid
