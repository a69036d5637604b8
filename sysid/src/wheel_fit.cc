#include "capsule/sysid/wheel_fit.h"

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
constexpr double kMinSlopeRun_m = 0.05;  // a window's slope needs this much rolling
constexpr double kFlatRise_m = 0.002;   // below it, with less rolling, the window is flat

// One sample of a window: what the momentum and the right-hand side need.
struct WheelSample {
  double pitch;       // delta, rad
  double pitch_rate;  // delta_dot, rad/s
  double speed;       // s_dot, m/s
  double com_z;       // the COM's height, m, and R_WB's (2, 0) and (2, 2): the axle is at
  double r20, r22;    // com_z - r20 c_x - r22 (-H)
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

}  // namespace

WheelFitResult FitWheel(const LogSeries& log, const robot::Robot& prior, const WheelFitOptions& options) {
  if (!(options.rate_hz > 0) || !(options.window_s > 0) || !(options.settle_s >= 0)) {
    throw std::invalid_argument("wheel fit: rate_hz and window_s must be > 0, settle_s >= 0");
  }
  Require(log, log.mode, "mode", 1);
  Require(log, log.gyro_rad_s, "gyro_rad_s", 3);
  Require(log, log.attitude_wxyz, "attitude_wxyz", 4);
  Require(log, log.servo_rate_rad_s, "servo_rate_rad_s (the servos' speed readings)", 2);
  LogSeries used;
  used.source = log.source;
  used.mode = log.mode;
  used.gyro_rad_s = log.gyro_rad_s;
  used.attitude_wxyz = log.attitude_wxyz;
  used.servo_rate_rad_s = log.servo_rate_rad_s;
  used.motor_cmd = log.motor_cmd;
  used.position_m = log.position_m;
  const bool has_position = !log.position_m.empty() && log.position_m.dims() >= 3;
  AlignOptions align;
  align.rate_hz = options.rate_hz;
  align.max_gap_s = 5.0 / options.rate_hz;
  const AlignedLog a = AlignLog(used, align);
  const std::size_t n = a.t_s.size();
  const double dt = 1.0 / options.rate_hz;
  const double r_wheel = prior.geometry.wheel_radius_m;

  // Samples usable in a window: wheel mode, valid, rotors off for settle_s.
  std::vector<char> usable(n, 0);
  const std::size_t settle = static_cast<std::size_t>(std::ceil(options.settle_s * options.rate_hz));
  std::size_t quiet = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    bool rotors_off = true;
    for (int i = 0; i < a.series.motor_cmd.dims(); ++i) rotors_off = rotors_off && a.series.motor_cmd.values(kk, i) == 0.0;
    const bool wheel = a.valid[k] && static_cast<LogMode>(static_cast<int>(a.series.mode.values(kk, 0))) == LogMode::kWheel;
    quiet = (wheel && rotors_off) ? quiet + 1 : 0;
    usable[k] = quiet > settle;
  }
  std::vector<WheelSample> samples(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    const dynamics::Vec4<double> q = a.series.attitude_wxyz.values.row(kk).transpose();
    WheelSample& s = samples[k];
    s.pitch = dynamics::YawPitchRollFromQuaternion(q)[1];
    s.pitch_rate = a.series.gyro_rad_s.values(kk, 1);
    s.speed = r_wheel * (0.5 * (a.series.servo_rate_rad_s.values(kk, 0) + a.series.servo_rate_rad_s.values(kk, 1)) +
                         s.pitch_rate);
    s.com_z = s.r20 = s.r22 = 0.0;
    if (has_position) {
      const dynamics::Mat3<double> R = dynamics::RotationFromQuaternion<double>(q);
      s.com_z = a.series.position_m.values(kk, 2);
      s.r20 = R(2, 0);
      s.r22 = R(2, 2);
    }
  }
  const std::size_t width = std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(options.window_s * options.rate_hz)));
  std::vector<std::pair<std::size_t, std::size_t>> windows;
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

  // Each window's slope from the axle's rise over the distance rolled, sin(beta) = dz / ds
  // (beta constant within it), the axle placed with H (the prior's, then the estimate's);
  // a window that rises without rolling far is left out.
  const std::vector<std::pair<std::size_t, std::size_t>> all_windows = windows;
  std::vector<double> slopes;
  std::size_t unknown_slope = 0;
  double max_slope = 0.0;
  auto place_windows = [&](double rotor_height_m) {
    const double cx = prior.geometry.com_offset_x_m;
    auto axle_z = [&](const WheelSample& w) { return w.com_z - w.r20 * cx + w.r22 * rotor_height_m; };
    windows.clear();
    slopes.clear();
    unknown_slope = 0;
    max_slope = 0.0;
    auto rolled = [&](std::size_t b, std::size_t e) {
      double ds = 0.0;
      for (std::size_t k = b; k < e; ++k) ds += 0.5 * dt * (samples[k].speed + samples[k + 1].speed);
      return ds;
    };
    for (const auto& [b0, e0] : all_windows) {
      // The span the slope is taken over: the window, widened by a window's width each side
      // (within usable samples, up to 2 s) until it has rolled kMinSlopeRun_m.
      std::size_t b = b0, e = e0;
      double ds = rolled(b, e);
      const std::size_t max_widen = static_cast<std::size_t>(std::lround(2.0 / dt));
      while (std::abs(ds) < kMinSlopeRun_m && e - b < max_widen) {
        const std::size_t step = e0 - b0;
        bool grew = false;
        if (b >= step && usable[b - step]) {
          std::size_t nb = b - step;
          bool ok = true;
          for (std::size_t k = nb; k < b; ++k) ok = ok && usable[k];
          if (ok) {
            b = nb;
            grew = true;
          }
        }
        if (e + step < n) {
          bool ok = true;
          for (std::size_t k = e + 1; k <= e + step; ++k) ok = ok && usable[k];
          if (ok) {
            e += step;
            grew = true;
          }
        }
        if (!grew) break;
        ds = rolled(b, e);
      }
      const double dz = axle_z(samples[e]) - axle_z(samples[b]);
      double beta = 0.0;
      if (std::abs(ds) >= kMinSlopeRun_m) {
        beta = std::asin(std::clamp(dz / ds, -0.9, 0.9));
      } else if (std::abs(dz) > kFlatRise_m) {
        ++unknown_slope;
        continue;
      }
      windows.emplace_back(b0, e0);
      slopes.push_back(beta);
      max_slope = std::max(max_slope, std::abs(beta));
    }
  };
  place_windows(prior.geometry.rotor_height_m);

  WheelFitResult result;
  result.fitted = prior;
  result.windows = windows.size();
  result.wheel_time_s = static_cast<double>(windows.size() * width) * dt;
  const std::array<double, 2> prior_values = {prior.geometry.rotor_height_m, prior.wheels.rolling_resistance};
  const std::array<double, 2> scale = {std::max(std::abs(prior_values[0]), 0.01), std::max(prior_values[1], 0.005)};
  std::ostringstream summary;
  if (result.wheel_time_s < options.min_wheel_time_s) {
    summary << log.source << ": " << result.wheel_time_s
            << " s of wheel-mode windows (mode wheel, rotors off for " << options.settle_s
            << " s, no gaps); the wheel fit needs at least " << options.min_wheel_time_s << " s";
    result.summary = summary.str();
    for (int j = 0; j < 2; ++j) {
      result.parameters.push_back({j == 0 ? kHeightKey : kRollingKey, prior_values[j], prior_values[j], 0.0, false});
    }
    return result;
  }
  const WheelConstants c{prior.body.mass_kg,          prior.wheels.mass_kg,   prior.wheels.inertia_kg_m2,
                         prior.body.inertia_kg_m2[1], prior.geometry.com_offset_x_m, r_wheel,
                         robot::kGravity};
  // The residual RMS at the prior normalises the residuals (the Huber width is in it).
  auto evaluate = [&](const std::array<double, 2>& z) {
    double sum = 0.0;
    for (std::size_t i = 0; i < windows.size(); ++i) {
      const auto [b, e] = windows[i];
      WindowResidual w(&samples, b, e, dt, &c, prior_values, scale, 1.0, slopes[i]);
      double r = 0.0;
      w(&z[0], &z[1], &r);
      sum += r * r;
    }
    return std::sqrt(sum / static_cast<double>(windows.size()));
  };
  result.prior_rms_n_s = evaluate({0.0, 0.0});
  const double sigma = std::max(result.prior_rms_n_s, 1e-9);

  std::array<double, 2> z = {0.0, 0.0};
  std::array<bool, 2> free = {true, true};
  ceres::Solver::Summary solver_summary;
  std::array<double, 2> var = {0.0, 0.0};
  // With positions, a second round places the axle with the estimated H for the slopes.
  for (int round = 0; round < (has_position ? 2 : 1); ++round) {
    if (round == 1) {
      if (!free[0]) break;
      place_windows(prior_values[0] + scale[0] * z[0]);
    }
    for (int pass = 0; pass < 3; ++pass) {
      ceres::Problem::Options po;
      po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
      ceres::Problem problem(po);
      ceres::HuberLoss loss(3.0);
      for (std::size_t i = 0; i < windows.size(); ++i) {
        const auto [b, e] = windows[i];
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<WindowResidual, 1, 1, 1>(
                                     new WindowResidual(&samples, b, e, dt, &c, prior_values, scale, sigma, slopes[i])),
                                 &loss, &z[0], &z[1]);
      }
      for (int j = 0; j < 2; ++j) {
        if (!free[j]) {
          z[j] = 0.0;
          problem.SetParameterBlockConstant(&z[j]);
        }
      }
      // The COM stays above the axle (h > 0 keeps l > 0), the resistance non-negative.
      if (free[0]) problem.SetParameterUpperBound(&z[0], 0, (-1e-3 - prior_values[0]) / scale[0]);
      if (free[1]) problem.SetParameterLowerBound(&z[1], 0, -prior_values[1] / scale[1]);
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = options.max_iterations;
      so.num_threads = 1;
      so.logging_type = ceres::SILENT;
      ceres::Solve(so, &problem, &solver_summary);
      // 1-sigma: (J^T J)^-1 times the residual variance s^2 = 2 C / (n - p).
      std::vector<std::pair<const double*, const double*>> blocks;
      for (int j = 0; j < 2; ++j) {
        if (free[j]) blocks.emplace_back(&z[j], &z[j]);
      }
      bool changed = false;
      if (blocks.empty()) break;
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::DENSE_SVD;
      co.min_reciprocal_condition_number = 1e-14;
      ceres::Covariance cov(co);
      const bool cov_ok = cov.Compute(blocks, &problem);
      const double dof = static_cast<double>(windows.size()) - static_cast<double>(blocks.size());
      const double s2 = dof > 0 ? 2.0 * solver_summary.final_cost / dof : 0.0;
      for (int j = 0; j < 2; ++j) {
        if (!free[j]) continue;
        double v = 0.0;
        if (cov_ok) cov.GetCovarianceBlock(&z[j], &z[j], &v);
        var[j] = v * s2;
        const double value = prior_values[j] + scale[j] * z[j];
        const double sd = scale[j] * std::sqrt(std::max(var[j], 0.0));
        if (!cov_ok || !(sd < kMaxRelativeSigma * std::max(std::abs(value), 0.1 * scale[j]))) {
          free[j] = false;
          changed = true;
        }
      }
      if (!changed) break;
    }
  }
  result.windows = windows.size();
  result.wheel_time_s = static_cast<double>(windows.size() * width) * dt;
  result.status = solver_summary.termination_type == ceres::CONVERGENCE ? FitStatus::kConverged : FitStatus::kNotConverged;
  for (int j = 0; j < 2; ++j) {
    FitParameter p;
    p.key = j == 0 ? kHeightKey : kRollingKey;
    p.prior = prior_values[j];
    p.identifiable = free[j];
    p.estimate = free[j] ? prior_values[j] + scale[j] * z[j] : prior_values[j];
    p.sigma = free[j] ? scale[j] * std::sqrt(std::max(var[j], 0.0)) : 0.0;
    if (free[j]) robot::SetParameter(result.fitted, p.key, p.estimate);
    result.parameters.push_back(p);
  }
  result.fitted_rms_n_s = evaluate({free[0] ? z[0] : 0.0, free[1] ? z[1] : 0.0});
  summary << "wheel fit on " << windows.size() << " windows of " << width * dt << " s (" << result.wheel_time_s
          << " s in wheel mode, rotors off), momentum residual RMS " << result.prior_rms_n_s << " -> "
          << result.fitted_rms_n_s << " N s; "
          << (has_position ? "slopes from the axle's rise, up to " + std::to_string(max_slope * 180 / M_PI).substr(0, 4) +
                                 " deg" + (unknown_slope ? ", " + std::to_string(unknown_slope) +
                                                              " windows rising without rolling left out" : "")
                           : std::string("no position in the log: flat ground assumed"))
          << ": " << solver_summary.BriefReport();
  result.summary = summary.str();
  return result;
}

}  // namespace capsule::sysid
