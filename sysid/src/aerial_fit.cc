#include "capsule/sysid/aerial_fit.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/math.h"
#include "capsule/robot/robot_file.h"

namespace capsule::sysid {
namespace {

using dynamics::Vec2;
using dynamics::Vec3;

// The estimated parameters, in the order of the residual's parameter blocks.
enum Param { kMaxThrust, kQuadratic, kDragTorque, kJx, kJy, kJz, kHeight, kComX, kDrag, kParamCount };
constexpr const char* kKeys[kParamCount] = {
    "rotors.max_thrust_n",     "rotors.thrust_curve_quadratic", "rotors.drag_torque_coeff_m",
    "body.inertia_kg_m2[0]",   "body.inertia_kg_m2[1]",         "body.inertia_kg_m2[2]",
    "geometry.rotor_height_m", "geometry.com_offset_x_m",       "body.linear_drag_n_s_m"};
constexpr const char* kTimeConstantKey = "rotors.time_constant_s";
// Relative sigma above which an estimate is not reported as a number.
constexpr double kMaxRelativeSigma = 0.3;
// Samples this long after the start of the log are left out (the thrust lag's start).
constexpr double kLagWarmUp_s = 1.0;

// One in-air sample, everything the residual needs, in B (FLU) and SI units.
struct Sample {
  double f[3];       // measured specific force
  double wdot[3];    // differentiated gyro
  double w[3];       // gyro
  double v_B[3];     // R_WB^T v_WB_W (zero without a velocity signal)
  double theta[2];   // servo angles
  // The steady thrust F_ss = F_max s_V ((1 - k) u + k u^2), s_V = (V / V_nom)^e, is linear
  // in the two series s_V u and s_V u^2, so its first-order lag is F_max ((1 - k) lag1 + k
  // lag2) exactly: the lag acts on the thrust, as in the model, not on the command.
  double lag1[2];    // lag of s_V u
  double lag2[2];    // lag of s_V u^2
};

struct Fixed {
  double mass_kg;
  double spacing_m;
  std::array<double, kParamCount> prior;
  std::array<double, kParamCount> scale;
  double sigma_f;  // residual normalisation (RMS at the prior)
  double sigma_w;
};

struct AerialResidual {
  AerialResidual(const Sample* s, const Fixed* fixed) : s_(s), fixed_(fixed) {}

  template <class T>
  T Value(int j, const T* z) const {
    return T(fixed_->prior[j]) + T(fixed_->scale[j]) * z[0];
  }

  template <class T>
  bool operator()(const T* fmax, const T* kq, const T* cq, const T* jx, const T* jy, const T* jz, const T* h,
                  const T* cx, const T* cd, const T* bias, T* r) const {
    dynamics::AerialParams<T> p{};
    p.rotor_spacing_m = T(fixed_->spacing_m);
    p.rotor_height_m = Value(kHeight, h);
    p.com_offset_x_m = Value(kComX, cx);
    p.rotor.drag_torque_coeff_m = Value(kDragTorque, cq);
    const T f_max = Value(kMaxThrust, fmax);
    const T k = Value(kQuadratic, kq);
    Vec2<T> thrust;
    for (int i = 0; i < 2; ++i) {
      thrust[i] = f_max * ((T(1) - k) * T(s_->lag1[i]) + k * T(s_->lag2[i]));
    }
    Vec3<T> force_B, torque_B;
    dynamics::RotorWrench_B(p, thrust, Vec2<T>(T(s_->theta[0]), T(s_->theta[1])), &force_B, &torque_B);
    const T drag = Value(kDrag, cd);
    const T m(fixed_->mass_kg);
    for (int a = 0; a < 3; ++a) {
      r[a] = (T(s_->f[a]) - bias[a] - (force_B[a] - drag * T(s_->v_B[a])) / m) / T(fixed_->sigma_f);
    }
    const Vec3<T> J(Value(kJx, jx), Value(kJy, jy), Value(kJz, jz));
    const Vec3<T> w(T(s_->w[0]), T(s_->w[1]), T(s_->w[2]));
    const Vec3<T> gyro_torque = w.cross(Vec3<T>(J.cwiseProduct(w)));
    for (int a = 0; a < 3; ++a) {
      r[3 + a] = (T(s_->wdot[a]) - (torque_B[a] - gyro_torque[a]) / J[a]) / T(fixed_->sigma_w);
    }
    return true;
  }

  static ceres::CostFunction* Create(const Sample* s, const Fixed* fixed) {
    return new ceres::AutoDiffCostFunction<AerialResidual, 6, 1, 1, 1, 1, 1, 1, 1, 1, 1, 3>(
        new AerialResidual(s, fixed));
  }

 private:
  const Sample* s_;
  const Fixed* fixed_;
};

// The in-air samples of an aligned log, ready for the residual (u_bar filled per tau_m).
struct Prepared {
  std::vector<Sample> samples;
  double dt_s = 0.0;
  double air_time_s = 0.0;
  bool has_velocity = false;
  bool has_servo = false;
  bool has_voltage = false;
  std::vector<std::size_t> index;  // grid index of each sample
  // s_V u and s_V u^2 of both rotors on the whole grid (the lag runs over all of it).
  std::vector<std::array<double, 4>> thrust_terms;
};

void RequireSignal(const LogSeries& log, const TimeSeries& s, const char* name, int dims) {
  if (s.empty()) throw std::invalid_argument(log.source + ": the aerial fit needs " + name + ", which the log lacks");
  if (dims > 0 && s.dims() != dims) {
    throw std::invalid_argument(log.source + ": the bi-copter model needs " + std::to_string(dims) + " columns of " +
                                name + "; the log has " + std::to_string(s.dims()));
  }
}

Prepared Prepare(const LogSeries& log, const robot::Robot& robot, const AerialFitOptions& o) {
  if (!(o.rate_hz >= 50.0 && o.rate_hz <= 5000.0)) throw std::invalid_argument("fit rate must be 50 to 5000 Hz");
  if (o.derivative_half_width < 1 || o.derivative_half_width > 50) {
    throw std::invalid_argument("derivative half-width must be 1 to 50 samples");
  }
  RequireSignal(log, log.gyro_rad_s, "gyro_rad_s", 3);
  RequireSignal(log, log.accel_mps2, "accel_mps2", 3);
  RequireSignal(log, log.motor_cmd, "motor_cmd", 2);
  RequireSignal(log, log.mode, "mode", 1);
  // Only the signals the model reads take part in the alignment.
  LogSeries used;
  used.source = log.source;
  used.gyro_rad_s = log.gyro_rad_s;
  used.accel_mps2 = log.accel_mps2;
  used.motor_cmd = log.motor_cmd;
  used.mode = log.mode;
  Prepared out;
  if (!log.velocity_mps.empty() && !log.attitude_wxyz.empty()) {
    used.velocity_mps = log.velocity_mps;
    used.attitude_wxyz = log.attitude_wxyz;
    out.has_velocity = true;
  }
  if (!log.servo_rad.empty()) {
    RequireSignal(log, log.servo_rad, "servo_rad", 2);
    used.servo_rad = log.servo_rad;
    out.has_servo = true;
  }
  if (!log.battery_v.empty()) {
    used.battery_v = log.battery_v;
    out.has_voltage = true;
  }
  AlignOptions align;
  align.rate_hz = o.rate_hz;
  align.max_gap_s = 5.0 / o.rate_hz;
  const AlignedLog a = AlignLog(used, align);
  const std::size_t n = a.t_s.size();
  const int N = o.derivative_half_width;
  out.dt_s = 1.0 / o.rate_hz;
  double sum_j2 = 0.0;
  for (int j = -N; j <= N; ++j) sum_j2 += j * j;
  const double e = robot.rotors.thrust_voltage_exponent;
  const double v_nom = robot.battery.nominal_voltage_v;
  out.thrust_terms.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    const double v = out.has_voltage ? a.series.battery_v.values(kk, 0) : v_nom;
    const double sv = e == 0.0 ? 1.0 : std::pow(v / v_nom, e);
    const double u1 = a.series.motor_cmd.values(kk, 0), u2 = a.series.motor_cmd.values(kk, 1);
    out.thrust_terms[k] = {sv * u1, sv * u1 * u1, sv * u2, sv * u2 * u2};
  }
  auto in_air = [&](std::size_t k) {
    return a.valid[k] && static_cast<LogMode>(static_cast<int>(a.series.mode.values(static_cast<Eigen::Index>(k), 0))) ==
                             LogMode::kAir;
  };
  // The thrust lag starts from the first command's steady thrust; its error has died out
  // after kLagWarmUp_s (5 tau_m at the search's largest tau_m, 0.2 s).
  const std::size_t warm_up = static_cast<std::size_t>(std::ceil(kLagWarmUp_s * o.rate_hz));
  for (std::size_t k = std::max<std::size_t>(static_cast<std::size_t>(N), warm_up); k + static_cast<std::size_t>(N) < n;
       ++k) {
    bool ok = true;
    for (int j = -N; j <= N && ok; ++j) ok = in_air(k + j);
    if (!ok) continue;
    Sample s{};
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    for (int c = 0; c < 3; ++c) {
      s.f[c] = a.series.accel_mps2.values(kk, c);
      s.w[c] = a.series.gyro_rad_s.values(kk, c);
      double d = 0.0;
      for (int j = -N; j <= N; ++j) d += j * a.series.gyro_rad_s.values(kk + j, c);
      s.wdot[c] = d / (sum_j2 * out.dt_s);
    }
    if (out.has_velocity) {
      const dynamics::Vec4<double> q = a.series.attitude_wxyz.values.row(kk).transpose();
      const Vec3<double> v_W = a.series.velocity_mps.values.row(kk).transpose();
      const Vec3<double> v_B = dynamics::RotationFromQuaternion(q).transpose() * v_W;
      for (int c = 0; c < 3; ++c) s.v_B[c] = v_B[c];
    }
    for (int i = 0; i < 2; ++i) s.theta[i] = out.has_servo ? a.series.servo_rad.values(kk, i) : 0.0;
    out.samples.push_back(s);
    out.index.push_back(k);
  }
  out.air_time_s = static_cast<double>(out.samples.size()) * out.dt_s;
  return out;
}

// The lagged thrust terms for time constant tau (exact discretisation of the first-order
// lag with the command held over each step), copied into the samples.
void ApplyLag(Prepared& p, double tau_s) {
  const double alpha = 1.0 - std::exp(-p.dt_s / tau_s);
  std::array<double, 4> lag = p.thrust_terms.empty() ? std::array<double, 4>{0, 0, 0, 0} : p.thrust_terms[0];
  std::size_t next = 0;
  for (std::size_t k = 0; k < p.thrust_terms.size(); ++k) {
    if (k > 0) {
      for (int c = 0; c < 4; ++c) lag[c] += alpha * (p.thrust_terms[k - 1][c] - lag[c]);
    }
    while (next < p.index.size() && p.index[next] == k) {
      Sample& s = p.samples[next];
      s.lag1[0] = lag[0];
      s.lag2[0] = lag[1];
      s.lag1[1] = lag[2];
      s.lag2[1] = lag[3];
      ++next;
    }
  }
}

std::array<double, kParamCount> PriorValues(const robot::Robot& r) {
  std::array<double, kParamCount> v{};
  for (int j = 0; j < kParamCount; ++j) v[j] = robot::GetParameter(r, kKeys[j]);
  return v;
}

// Typical magnitudes: the unit of the normalised unknowns z_j.
std::array<double, kParamCount> Scales(const robot::Robot& r, const std::array<double, kParamCount>& prior) {
  const double floor[kParamCount] = {1.0, 0.1, 0.005, 1e-3, 1e-3, 1e-3, 0.01, 0.01, 0.05};
  std::array<double, kParamCount> s{};
  for (int j = 0; j < kParamCount; ++j) s[j] = std::max(std::abs(prior[j]), floor[j]);
  (void)r;
  return s;
}

struct Residuals {
  std::vector<std::array<double, 6>> r;  // unnormalised: specific force (m/s^2), angular accel (rad/s^2)
};

// Residuals of fixed parameter values (no normalisation), bias as given.
Residuals Evaluate(const Prepared& p, const Fixed& fixed_in, const std::array<double, kParamCount>& values,
                   const std::array<double, 3>& bias) {
  Fixed fixed = fixed_in;
  fixed.prior = values;
  fixed.sigma_f = 1.0;
  fixed.sigma_w = 1.0;
  Residuals out;
  out.r.resize(p.samples.size());
  const double zero = 0.0;
  for (std::size_t k = 0; k < p.samples.size(); ++k) {
    AerialResidual res(&p.samples[k], &fixed);
    res(&zero, &zero, &zero, &zero, &zero, &zero, &zero, &zero, &zero, bias.data(), out.r[k].data());
  }
  return out;
}

PredictionError ErrorOf(const Residuals& r) {
  PredictionError e;
  e.samples = r.r.size();
  if (r.r.empty()) return e;
  double sf = 0.0, sw = 0.0;
  for (const auto& x : r.r) {
    sf += x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    sw += x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
  }
  e.specific_force_mps2 = std::sqrt(sf / static_cast<double>(3 * r.r.size()));
  e.angular_accel_rad_s2 = std::sqrt(sw / static_cast<double>(3 * r.r.size()));
  return e;
}

// The accelerometer bias that best explains the residuals of `values`: their mean.
std::array<double, 3> MeanForceResidual(const Prepared& p, const Fixed& fixed, const std::array<double, kParamCount>& v) {
  const Residuals r = Evaluate(p, fixed, v, {0, 0, 0});
  std::array<double, 3> b{0, 0, 0};
  for (const auto& x : r.r) {
    for (int a = 0; a < 3; ++a) b[a] += x[a];
  }
  for (int a = 0; a < 3; ++a) b[a] /= std::max<std::size_t>(1, r.r.size());
  return b;
}

struct Solve {
  std::array<double, kParamCount> z{};
  std::array<double, 3> bias{};
  double cost = 0.0;
  bool converged = false;
  std::string report;
};

class Problem {
 public:
  Problem(const Prepared& p, const Fixed& fixed, const std::vector<bool>& free, std::size_t stride)
      : fixed_(fixed), free_(free) {
    z_.fill(0.0);
    bias_ = MeanForceResidual(p, fixed, fixed.prior);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(po);
    loss_ = std::make_unique<ceres::HuberLoss>(3.0);
    for (std::size_t k = 0; k < p.samples.size(); k += stride) {
      problem_->AddResidualBlock(AerialResidual::Create(&p.samples[k], &fixed_), loss_.get(), &z_[0], &z_[1], &z_[2],
                                 &z_[3], &z_[4], &z_[5], &z_[6], &z_[7], &z_[8], bias_.data());
      ++residual_blocks_;
    }
    for (int j = 0; j < kParamCount; ++j) {
      if (!free_[j]) problem_->SetParameterBlockConstant(&z_[j]);
    }
    // Inertias and the thrust scale stay positive.
    for (int j : {kMaxThrust, kJx, kJy, kJz}) {
      if (free_[j]) problem_->SetParameterLowerBound(&z_[j], 0, -0.9);
    }
  }

  Solve Run(int max_iterations) {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = max_iterations;
    so.num_threads = 1;
    so.function_tolerance = 1e-9;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem_.get(), &summary);
    Solve s;
    s.z = z_;
    s.bias = bias_;
    s.cost = summary.final_cost;
    s.converged = summary.termination_type == ceres::CONVERGENCE;
    s.report = summary.BriefReport();
    return s;
  }

  // J^T J of the free unknowns (z), robustified as Ceres sees it.
  Eigen::MatrixXd Information() {
    ceres::Problem::EvaluateOptions eo;
    for (int j = 0; j < kParamCount; ++j) {
      if (free_[j]) eo.parameter_blocks.push_back(&z_[j]);
    }
    eo.parameter_blocks.push_back(bias_.data());
    ceres::CRSMatrix jac;
    problem_->Evaluate(eo, nullptr, nullptr, nullptr, &jac);
    Eigen::MatrixXd JtJ = Eigen::MatrixXd::Zero(jac.num_cols, jac.num_cols);
    for (int row = 0; row < jac.num_rows; ++row) {
      for (int a = jac.rows[row]; a < jac.rows[row + 1]; ++a) {
        for (int b = jac.rows[row]; b < jac.rows[row + 1]; ++b) {
          JtJ(jac.cols[a], jac.cols[b]) += jac.values[a] * jac.values[b];
        }
      }
    }
    return JtJ;
  }

  // Variances of the free z_j from ceres::Covariance (unscaled: (J^T J)^-1); false when
  // the covariance is rank-deficient.
  bool Covariance(std::array<double, kParamCount>* var) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;  // fails on a rank-deficient Jacobian
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int j = 0; j < kParamCount; ++j) {
      if (free_[j]) blocks.emplace_back(&z_[j], &z_[j]);
    }
    if (!cov.Compute(blocks, problem_.get())) return false;
    var->fill(0.0);
    for (int j = 0; j < kParamCount; ++j) {
      if (!free_[j]) continue;
      double v = 0.0;
      cov.GetCovarianceBlock(&z_[j], &z_[j], &v);
      (*var)[j] = v;
    }
    return true;
  }

  std::size_t residual_blocks() const { return residual_blocks_; }

 private:
  Fixed fixed_;
  std::vector<bool> free_;
  std::array<double, kParamCount> z_{};
  std::array<double, 3> bias_{};
  std::unique_ptr<ceres::HuberLoss> loss_;
  std::unique_ptr<ceres::Problem> problem_;
  std::size_t residual_blocks_ = 0;
};

std::array<double, kParamCount> ValuesOf(const Fixed& fixed, const std::array<double, kParamCount>& z) {
  std::array<double, kParamCount> v{};
  for (int j = 0; j < kParamCount; ++j) v[j] = fixed.prior[j] + fixed.scale[j] * z[j];
  return v;
}

Fixed MakeFixed(const Prepared& p, const robot::Robot& prior) {
  Fixed fixed;
  fixed.mass_kg = prior.body.mass_kg;
  fixed.spacing_m = prior.geometry.rotor_spacing_m;
  fixed.prior = PriorValues(prior);
  fixed.scale = Scales(prior, fixed.prior);
  fixed.sigma_f = 1.0;
  fixed.sigma_w = 1.0;
  const PredictionError e = ErrorOf(Evaluate(p, fixed, fixed.prior, MeanForceResidual(p, fixed, fixed.prior)));
  fixed.sigma_f = std::max(e.specific_force_mps2, 1e-6);
  fixed.sigma_w = std::max(e.angular_accel_rad_s2, 1e-6);
  return fixed;
}


// Integrated autocorrelation time of the residuals, tau_int = 1 + 2 sum_l rho(l) (summed
// until rho drops below 0.05, at most 200 lags), the largest of the six channels. Least
// squares treats the residuals as independent; with correlated ones the variances are
// this many times larger.
double CorrelationTime(const Prepared& p, const Fixed& fixed, const std::array<double, kParamCount>& values,
                       const std::array<double, 3>& bias, std::size_t stride) {
  Residuals r = Evaluate(p, fixed, values, bias);
  // The samples the fit used (every stride-th).
  std::size_t used = 0;
  for (std::size_t k = 0; k < r.r.size(); k += stride) r.r[used++] = r.r[k];
  r.r.resize(used);
  const std::size_t n = r.r.size();
  double worst = 1.0;
  for (int c = 0; c < 6; ++c) {
    double mean = 0.0;
    for (const auto& x : r.r) mean += x[c];
    mean /= static_cast<double>(n);
    double var = 0.0;
    for (const auto& x : r.r) var += (x[c] - mean) * (x[c] - mean);
    if (!(var > 0.0)) continue;
    double t_int = 1.0;
    for (std::size_t lag = 1; lag <= 200 && lag < n / 4; ++lag) {
      double acc = 0.0;
      for (std::size_t k = 0; k + lag < n; ++k) acc += (r.r[k][c] - mean) * (r.r[k + lag][c] - mean);
      const double rho = acc / var;
      if (rho < 0.05) break;
      t_int += 2.0 * rho;
    }
    worst = std::max(worst, t_int);
  }
  return worst;
}

}  // namespace

PredictionError EvaluateAerial(const LogSeries& log, const robot::Robot& model, const AerialFitOptions& options) {
  Prepared p = Prepare(log, model, options);
  ApplyLag(p, model.rotors.time_constant_s);
  Fixed fixed = MakeFixed(p, model);
  return ErrorOf(Evaluate(p, fixed, fixed.prior, MeanForceResidual(p, fixed, fixed.prior)));
}

AerialFitResult FitAerial(const LogSeries& log, const robot::Robot& prior, const AerialFitOptions& options) {
  AerialFitResult result;
  result.fitted = prior;
  // The IMU's delay d (whole samples of the fit's grid): its samples are moved d earlier,
  // so that each one meets the commands and servo angles of the instant it measured.
  auto shifted = [&](int d) {
    LogSeries s = log;
    for (double& t : s.gyro_rad_s.t_s) t -= d / options.rate_hz;
    for (double& t : s.accel_mps2.t_s) t -= d / options.rate_hz;
    return s;
  };
  Prepared p = Prepare(log, prior, options);
  result.air_time_s = p.air_time_s;
  if (p.air_time_s < 1.0) {
    result.status = FitStatus::kNotEnoughData;
    std::ostringstream os;
    os << log.source << ": " << p.air_time_s << " s in the air (mode air, no gaps); the fit needs at least 1 s";
    result.summary = os.str();
    return result;
  }
  std::vector<bool> free(kParamCount, true);
  if (!p.has_velocity) free[kDrag] = false;  // drag needs the velocity

  // One normalisation for every candidate: the residual RMS at the prior.
  ApplyLag(p, prior.rotors.time_constant_s);
  const Fixed fixed_prior = MakeFixed(p, prior);
  // Mean solved cost per sample of a prepared log at motor time constant tau.
  auto mean_cost = [&](Prepared& q, double tau_s, std::size_t stride) {
    ApplyLag(q, tau_s);
    Problem prob(q, fixed_prior, free, stride);
    return prob.Run(20).cost / static_cast<double>(prob.residual_blocks());
  };
  int delay = 0;
  double tau = prior.rotors.time_constant_s;
  // The searches solve on every search_stride-th sample (about 4000 of them), the final
  // fit on at most about 50000 (beyond that, longer logs add little: neighbouring
  // residuals are correlated through the gyro derivative).
  const std::size_t search_stride = std::max<std::size_t>(4, p.samples.size() / 4000);
  const std::size_t final_stride = std::max<std::size_t>(1, p.samples.size() / 50000);
  const int max_delay = static_cast<int>(std::floor(options.max_sensor_delay_s * options.rate_hz + 1e-9));
  // Golden-section search of the solved cost over log(tau) in [2 ms, 200 ms] at IMU
  // delay d; returns the cost at the best tau.
  auto search_tau = [&](int d, double* best_tau) {
    Prepared q = Prepare(shifted(d), prior, options);
    auto cost = [&](double log_t) { return mean_cost(q, std::exp(log_t), search_stride); };
    double lo = std::log(0.002), hi = std::log(0.2);
    const double g = (std::sqrt(5.0) - 1.0) / 2.0;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double c1 = cost(x1), c2 = cost(x2);
    for (int it = 0; it < 11; ++it) {
      if (c1 < c2) {
        hi = x2;
        x2 = x1;
        c2 = c1;
        x1 = hi - g * (hi - lo);
        c1 = cost(x1);
      } else {
        lo = x1;
        x1 = x2;
        c1 = c2;
        x2 = lo + g * (hi - lo);
        c2 = cost(x2);
      }
    }
    *best_tau = std::exp(0.5 * (lo + hi));
    return std::min(c1, c2);
  };
  // Delay and motor lag trade off along a ridge, so they are searched jointly: the best
  // tau for d = 0, 1, 2, ... while the cost keeps falling (it is unimodal in d).
  if (options.fit_motor_time_constant) {
    double best = 1e300;
    for (int d = 0; d <= max_delay; ++d) {
      double t = tau;
      const double c = search_tau(d, &t);
      if (c >= best) break;
      best = c;
      delay = d;
      tau = t;
    }
  } else if (max_delay > 0) {
    double best = 1e300;
    for (int d = 0; d <= max_delay; ++d) {
      Prepared q = Prepare(shifted(d), prior, options);
      const double c = mean_cost(q, tau, search_stride);
      if (c >= best) break;
      best = c;
      delay = d;
    }
  }
  p = Prepare(shifted(delay), prior, options);
  double tau_sigma = 0.0;
  bool tau_identifiable = false;
  if (options.fit_motor_time_constant) {
    // Profile curvature: sigma^2 = s^2 / C'' with C = 1/2 sum r^2 re-solved at each tau
    // (so the other parameters follow), s^2 = 2 C / (n - p); times the residuals'
    // correlation time below.
    const double h = 0.05 * tau;
    const double n_res = static_cast<double>(p.samples.size() * 6);
    const double cm = mean_cost(p, tau - h, search_stride / 4), c0 = mean_cost(p, tau, search_stride / 4),
                 cp = mean_cost(p, tau + h, search_stride / 4);
    const double per_sample_curvature = (cp - 2 * c0 + cm) / (h * h);
    const double curvature = per_sample_curvature * static_cast<double>(p.samples.size());
    const double s2 = 2.0 * c0 * static_cast<double>(p.samples.size()) / (n_res - kParamCount - 4);
    if (curvature > 0 && std::isfinite(curvature)) {
      tau_sigma = std::sqrt(s2 / curvature);
      tau_identifiable = tau_sigma < kMaxRelativeSigma * tau && tau > 0.0021 && tau < 0.199;
    }
    if (!tau_identifiable) tau = prior.rotors.time_constant_s;
  }
  ApplyLag(p, tau);
  const Fixed fixed = fixed_prior;

  // Solve; hold parameters the log does not excite at their prior and solve again.
  Solve s;
  std::array<double, kParamCount> var{};
  double corr_time = 1.0;
  for (int round = 0; round < kParamCount; ++round) {
    Problem prob(p, fixed, free, final_stride);
    s = prob.Run(options.max_iterations);
    // Rank check on J^T J of the free z (bias block last, always kept).
    Eigen::MatrixXd info = prob.Information();
    std::vector<int> map;
    for (int j = 0; j < kParamCount; ++j) {
      if (free[j]) map.push_back(j);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(info);
    const double max_ev = eig.eigenvalues().maxCoeff();
    int drop = -1;
    if (eig.eigenvalues().minCoeff() < 1e-9 * max_ev) {
      const Eigen::VectorXd v = eig.eigenvectors().col(0);
      double best = 0.0;
      for (std::size_t c = 0; c < map.size(); ++c) {
        if (std::abs(v[static_cast<Eigen::Index>(c)]) > best) {
          best = std::abs(v[static_cast<Eigen::Index>(c)]);
          drop = map[c];
        }
      }
    }
    if (drop < 0) {
      const std::size_t dof = std::max<std::size_t>(prob.residual_blocks() * 6, map.size() + 4) - map.size() - 3;
      const double s2 = 2.0 * s.cost / static_cast<double>(dof);
      if (!prob.Covariance(&var)) {
        // Rank-deficient for Ceres although not by the eigenvalue test: drop the parameter
        // with the least information.
        double least = 1e300;
        for (std::size_t c = 0; c < map.size(); ++c) {
          if (info(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c)) < least) {
            least = info(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c));
            drop = map[c];
          }
        }
      } else {
        corr_time = CorrelationTime(p, fixed, ValuesOf(fixed, s.z), s.bias, final_stride);
        for (int j = 0; j < kParamCount; ++j) var[j] *= s2 * corr_time;
        double worst = kMaxRelativeSigma;
        for (int j = 0; j < kParamCount; ++j) {
          if (!free[j]) continue;
          const double rel = std::sqrt(var[j]);  // z is in units of the scale
          if (rel > worst) {
            worst = rel;
            drop = j;
          }
        }
      }
    }
    if (drop < 0) break;
    free[drop] = false;
  }

  const auto values = ValuesOf(fixed, s.z);
  for (int j = 0; j < kParamCount; ++j) {
    FitParameter fp;
    fp.key = kKeys[j];
    fp.prior = fixed.prior[j];
    fp.identifiable = free[j];
    fp.estimate = free[j] ? values[j] : fixed.prior[j];
    fp.sigma = free[j] ? fixed.scale[j] * std::sqrt(var[j]) : 0.0;
    if (free[j]) robot::SetParameter(result.fitted, fp.key, fp.estimate);
    result.parameters.push_back(fp);
  }
  FitParameter tp;
  tp.key = kTimeConstantKey;
  tp.prior = prior.rotors.time_constant_s;
  tp.identifiable = tau_identifiable;
  tp.estimate = tau;
  tp.sigma = tau_identifiable ? tau_sigma * std::sqrt(corr_time) : 0.0;
  if (tau_identifiable) result.fitted.rotors.time_constant_s = tau;
  result.parameters.push_back(tp);
  result.accel_bias_mps2 = {s.bias[0], s.bias[1], s.bias[2]};
  result.imu_delay_s = delay / options.rate_hz;
  result.residual_correlation_samples = corr_time;

  result.prior_error = EvaluateAerial(log, prior, options);
  result.fitted_error = EvaluateAerial(log, result.fitted, options);
  result.status = s.converged ? FitStatus::kConverged : FitStatus::kNotConverged;
  std::ostringstream os;
  os << "aerial fit on " << p.samples.size() << " in-air samples (" << p.air_time_s << " s), IMU delay "
     << result.imu_delay_s * 1e3 << " ms, residual correlation " << corr_time << " samples: " << s.report
     << (p.has_servo ? "" : "; no servo angles in the log, tilt taken as 0")
     << (p.has_velocity ? "" : "; no velocity, drag held at its prior")
     << (p.has_voltage ? "" : "; no battery voltage, nominal voltage used");
  result.summary = os.str();
  return result;
}

}  // namespace capsule::sysid
