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

#include "capsule/dynamics/golden_section.h"
#include "capsule/dynamics/math.h"
#include "capsule/robot/robot_file.h"
#include "capsule/sysid/flight_phases.h"
#include "capsule/sysid/multirotor.h"
#include "aerial_cost.h"

namespace capsule::sysid {
namespace {

using dynamics::Vec3;

constexpr int kParamCount = kAerialUnknownCount;
constexpr const char* kKeys[kParamCount] = {
    "rotors.max_thrust_n",     "rotors.thrust_curve_quadratic", "rotors.drag_torque_coeff_m",
    "body.inertia_kg_m2[0]",   "body.inertia_kg_m2[1]",         "body.inertia_kg_m2[2]",
    "geometry.rotor_height_m", "geometry.com_offset_x_m",       "body.linear_drag_n_s_m",
    "rotors.rotor_drag_n_s_m", "rotors.rotor_drag_moment_n_s",  "body.mass_kg"};
constexpr const char* kTimeConstantKey = "rotors.time_constant_s";
constexpr const char* kVoltageExponentKey = "rotors.thrust_voltage_exponent";
// Relative sigma above which an estimate is not reported as a number.
constexpr double kMaxRelativeSigma = 0.3;
// The least span of the in-air battery voltage (max / min - 1) for its thrust exponent.
constexpr double kMinVoltageSpread = 0.03;
// Samples this long after the start of the log are left out (the thrust lag's start).
constexpr double kLagWarmUp_s = 1.0;
// wheels.inertia_kg_m2 at or below this (the robot file's least value) is a rigid body.
constexpr double kRigidAssemblyInertia_kg_m2 = 1e-7;
// At most this many samples of measured and predicted signals are kept for plots.
constexpr std::size_t kMaxPredictionSamples = 20000;

using Sample = AerialSample;

// The residual's priors, scales and normalisations (AerialResidualModel), and what the
// fit judges the estimates by.
struct Fixed : AerialResidualModel {
  double mass_kg;
  // The least magnitude each parameter is judged against (References): from the robot's
  // mass and the airframe's geometry, never from the prior.
  std::array<double, kParamCount> floor;
  // The angular acceleration left out of the solve (the gyro's delay not found): only the
  // three specific-force residuals of a sample count.
  bool torque_unused = false;
  // The written-out Jacobian (aerial_residual.h); false: automatic differentiation.
  bool analytic_derivatives = true;
};

// The log aligned once on the fit's grid (only the signals the model reads).
struct Grid {
  AlignedLog a;
  Airframe airframe;
  bool has_velocity = false;
  bool has_servo = false;
  bool has_voltage = false;
  // u_i and u_i^2 of every rotor on the whole grid (the lag runs over all of it): row k
  // holds 2 N values; and the voltage factor s_V = (V / V_nom)^e of each grid point.
  std::vector<double> thrust_terms;
  std::vector<double> voltage_scale;
  double nominal_voltage_v = 1.0;
  // The k of the rotor speed fraction n_i = sqrt((1 - k) l1_i + k l2_i) in the rotor-drag
  // terms: the latest estimate of k (the terms are small; their change with k within a
  // solve is left out).
  double rotor_speed_quadratic = 0.0;
  // The rotors' and assemblies' own angular momentum (AerialSample::hr; the bi-copter's,
  // from the robot file): I_p Omega_max (N m s, one propeller at full-command speed), I_a
  // (kg m^2, one assembly about its shaft), and the tilt rates theta_i_dot per grid point
  // (2 a point: the logged servo speeds, else the servo angles' centred difference).
  bool rotor_momentum = false;
  double spin_momentum_n_m_s = 0.0;
  double assembly_inertia_kg_m2 = 0.0;
  // Per grid point k (4 values): I_a (theta_1_dot + theta_2_dot) (N m s, about y_B) at k,
  // and the assemblies' gyroscopic torque over the step from k - 1 to k (3, N m; zero at
  // k = 0): w at the step's ends' mean times I_a times the step's mean tilt rate.
  std::vector<double> assembly_terms;
  std::size_t rotors = 0;
  FlightPhases phases;             // the in-air detection on the grid
  std::vector<std::size_t> air_prefix;  // air_prefix[k]: in-air grid points before k
  // Per grid point and rotor: t_i, p_i x t_i, s_i t_i (9 values) at that point's servo
  // angle; and v_B = R_WB^T v_WB_W (3, with a velocity signal).
  std::vector<double> rotor_basis;
  std::vector<double> v_B;
  // The torque side's averaging weights c_-N..c_N (aerial_residual.h, AveragingWeights),
  // and the weights of the sample alone (1 at j = 0) that the delay search uses.
  std::vector<double> torque_weights;
  std::vector<double> point_weights;
  std::vector<std::string> notes;  // for the summary
};

// The in-air samples at one IMU delay, ready for the residual (a/m/s filled per tau_m).
struct Prepared {
  std::vector<Sample> samples;
  double dt_s = 0.0;
  double air_time_s = 0.0;
  const Grid* grid = nullptr;
  std::vector<std::size_t> index;  // grid index of each sample's commands
  // The battery voltage is a sensor reading sampled with the IMU: the command of grid
  // point k is scaled by the voltage of k + voltage_shift (the gyro's delay).
  int voltage_shift = 0;
  // The accelerometer's delay: the velocity of the rotor drag is read at k + accel_shift.
  int accel_shift = 0;
  // The torque side averaged over the derivative's window (Grid::torque_weights), or
  // taken at the sample alone (the delay search's sets).
  const std::vector<double>* torque_weights = nullptr;
};

std::string Num(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

void RequireSignal(const LogSeries& log, const TimeSeries& s, const char* name, int dims, const std::string& model) {
  if (s.empty()) throw std::invalid_argument(log.source + ": the aerial fit needs " + name + ", which the log lacks");
  if (dims > 0 && s.dims() != dims) {
    throw std::invalid_argument(log.source + ": the " + model + " model needs " + std::to_string(dims) +
                                " columns of " + name + "; the log has " + std::to_string(s.dims()) +
                                " (airframe: in the robot file)");
  }
}

// s_V = (V / V_nom)^e on the whole grid (1 without a voltage signal).
void SetVoltageExponent(Grid& g, double e) {
  const std::size_t n = g.a.t_s.size();
  g.voltage_scale.assign(n, 1.0);
  if (!g.has_voltage || e == 0.0) return;
  for (std::size_t k = 0; k < n; ++k) {
    g.voltage_scale[k] = std::pow(g.a.series.battery_v.values(static_cast<Eigen::Index>(k), 0) / g.nominal_voltage_v, e);
  }
}

// The prior's collective thrust on the whole grid, N: the sum over the rotors of the lag
// (tau_m) of the steady thrust F_max s_V ((1 - k) u + k u^2), as the fit models it.
std::vector<double> PriorCollectiveThrust(const Grid& g, const robot::Robot& robot) {
  const std::size_t n = g.a.t_s.size(), nt = 2 * g.rotors;
  const double dt = n > 1 ? g.a.t_s[1] - g.a.t_s[0] : 0.0;
  const double alpha = 1.0 - std::exp(-dt / robot.rotors.time_constant_s);
  const double k = robot.rotors.thrust_curve_quadratic;
  std::vector<double> lag(nt), thrust(n);
  for (std::size_t c = 0; c < nt && n > 0; ++c) lag[c] = g.voltage_scale[0] * g.thrust_terms[c];
  for (std::size_t j = 0; j < n; ++j) {
    if (j > 0) {
      for (std::size_t c = 0; c < nt; ++c) {
        lag[c] += alpha * (g.voltage_scale[j - 1] * g.thrust_terms[(j - 1) * nt + c] - lag[c]);
      }
    }
    double sum = 0.0;
    for (std::size_t i = 0; i < g.rotors; ++i) sum += (1.0 - k) * lag[2 * i] + k * lag[2 * i + 1];
    thrust[j] = robot.rotors.max_thrust_n * sum;
  }
  return thrust;
}

// Per rotor at grid point kg (read at the gyro's index by ApplyLag: the servo angle is a
// sensor reading sampled with the IMU): t_i, p_i x t_i and s_i t_i, appended to *basis.
void AppendBasis(const Grid& g, Eigen::Index kg, std::vector<double>* basis) {
  for (std::size_t i = 0; i < g.rotors; ++i) {
    const RotorLayout& r = g.airframe.rotors[i];
    const double theta = (r.servo && g.has_servo) ? g.a.series.servo_rad.values(kg, *r.servo) : 0.0;
    const Eigen::Vector3d t = ThrustDirection(r, theta);
    const Eigen::Vector3d m = r.position_m.cross(t);
    for (int c = 0; c < 3; ++c) basis->push_back(t[c]);
    for (int c = 0; c < 3; ++c) basis->push_back(m[c]);
    for (int c = 0; c < 3; ++c) basis->push_back(r.spin * t[c]);
  }
}

// The per-grid-point terms ApplyLag reads (the rotors' basis at each point's servo angle,
// v_B) and the torque side's weights.
void FillGridTerms(const AerialFitOptions& o, Grid* grid) {
  Grid& g = *grid;
  const std::size_t n = g.a.t_s.size();
  g.rotor_basis.reserve(n * g.rotors * 9);
  for (std::size_t k = 0; k < n; ++k) AppendBasis(g, static_cast<Eigen::Index>(k), &g.rotor_basis);
  if (g.has_velocity) {
    g.v_B.resize(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Index kk = static_cast<Eigen::Index>(k);
      const dynamics::Vec4<double> q = g.a.series.attitude_wxyz.values.row(kk).transpose();
      const Vec3<double> v_W = g.a.series.velocity_mps.values.row(kk).transpose();
      const Vec3<double> v_B = dynamics::RotationFromQuaternion(q).transpose() * v_W;
      for (int c = 0; c < 3; ++c) g.v_B[3 * k + static_cast<std::size_t>(c)] = v_B[c];
    }
  }
  g.torque_weights = AveragingWeights(o.derivative_half_width);
  g.point_weights.assign(g.torque_weights.size(), 0.0);
  g.point_weights[g.point_weights.size() / 2] = 1.0;
}

// The bi-copter's rotor momentum terms (Grid::rotor_momentum) from the robot file, with
// the tilt rates from the log's servo speeds or, without them, from the servo angles.
void SetRotorMomentum(const robot::Robot& robot, bool has_servo_rate, Grid* grid) {
  Grid& g = *grid;
  if (robot.airframe.model != robot::AirframeModel::kBicopter) return;
  g.spin_momentum_n_m_s = robot.rotors.spin_inertia_kg_m2 * robot.rotors.max_speed_rad_s;
  // The robot file's least wheels.inertia_kg_m2 (it cannot hold 0) marks a rigid body:
  // those terms are left out (a torque of 1e-5 of J_y's, below the fit's resolution, that
  // only slows the solves along directions the log leaves flat).
  const bool rigid = robot.wheels.inertia_kg_m2 <= kRigidAssemblyInertia_kg_m2;
  g.assembly_inertia_kg_m2 = g.has_servo && !rigid ? robot.wheels.inertia_kg_m2 : 0.0;
  g.rotor_momentum = g.spin_momentum_n_m_s > 0.0 || g.assembly_inertia_kg_m2 > 0.0;
  const std::size_t n = g.a.t_s.size();
  g.assembly_terms.assign(4 * n, 0.0);
  if (!g.has_servo || n < 3 || g.assembly_inertia_kg_m2 == 0.0) return;
  const Eigen::MatrixXd& servo = g.a.series.servo_rad.values;
  const Eigen::MatrixXd& gyro = g.a.series.gyro_rad_s.values;
  const double I_a = g.assembly_inertia_kg_m2;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    double rate = 0.0;  // theta_1_dot + theta_2_dot
    if (has_servo_rate) {
      rate = g.a.series.servo_rate_rad_s.values(kk, 0) + g.a.series.servo_rate_rad_s.values(kk, 1);
    } else {
      const Eigen::Index lo = std::max<Eigen::Index>(kk - 1, 0);
      const Eigen::Index hi = std::min<Eigen::Index>(kk + 1, static_cast<Eigen::Index>(n) - 1);
      rate = (servo(hi, 0) - servo(lo, 0) + servo(hi, 1) - servo(lo, 1)) /
             (g.a.t_s[static_cast<std::size_t>(hi)] - g.a.t_s[static_cast<std::size_t>(lo)]);
    }
    double* out = &g.assembly_terms[4 * k];
    out[0] = I_a * rate;
    if (k == 0) continue;
    // The step's mean tilt rate: the servo's rate steps at every command, so within a step
    // it is not the logged one at either end; the angles' change over it is exact.
    const double dt = g.a.t_s[k] - g.a.t_s[k - 1];
    const double h_y = I_a * (servo(kk, 0) - servo(kk - 1, 0) + servo(kk, 1) - servo(kk - 1, 1)) / dt;
    const double w_x = 0.5 * (gyro(kk - 1, 0) + gyro(kk, 0)), w_z = 0.5 * (gyro(kk - 1, 2) + gyro(kk, 2));
    out[1] = -w_z * h_y;  // w x (0, h_y, 0)
    out[2] = 0.0;
    out[3] = w_x * h_y;
  }
  if (!has_servo_rate) g.notes.push_back("no servo speeds in the log, tilt rates from the servo angles");
}

Grid AlignForFit(const LogSeries& log, const robot::Robot& robot, const AerialFitOptions& o) {
  if (!(o.rate_hz >= 50.0 && o.rate_hz <= 5000.0)) throw std::invalid_argument("fit rate must be 50 to 5000 Hz");
  if (o.derivative_half_width < 1 || o.derivative_half_width > 50) {
    throw std::invalid_argument("derivative half-width must be 1 to 50 samples");
  }
  Grid g;
  g.airframe = AirframeOf(robot);
  g.rotors = g.airframe.rotors.size();
  const std::string& model = g.airframe.name;
  RequireSignal(log, log.gyro_rad_s, "gyro_rad_s", 3, model);
  RequireSignal(log, log.accel_mps2, "accel_mps2", 3, model);
  RequireSignal(log, log.motor_cmd, "motor_cmd", 0, model);
  // Only the signals the model reads take part in the alignment; the mode and the
  // position are votes of the in-air detection (auxiliary: they neither cut the span nor
  // invalidate the measurements).
  LogSeries used = SelectSignals(log, {&LogSeries::gyro_rad_s, &LogSeries::accel_mps2, &LogSeries::mode,
                                       &LogSeries::position_m});
  used.motor_cmd = RotorCommands(log, g.airframe);
  used.motor_unit = robot::MotorCommandUnit::kNormalised;
  const std::vector<int> unused = ActiveOutputsNotRotors(log, g.airframe);
  if (!unused.empty()) {
    std::string list;
    for (int out : unused) list += (list.empty() ? "" : ", ") + std::to_string(out);
    g.notes.push_back("the log's outputs " + list + " vary but are no rotor of the airframe (airframe.motor_outputs)");
  }
  if (!log.velocity_mps.empty() && !log.attitude_wxyz.empty()) {
    used.velocity_mps = log.velocity_mps;
    used.attitude_wxyz = log.attitude_wxyz;
    g.has_velocity = true;
  }
  if (g.airframe.tilting() && !log.servo_rad.empty()) {
    if (log.servo_rad.dims() < g.airframe.servo_count()) {
      RequireSignal(log, log.servo_rad, "servo_rad", g.airframe.servo_count(), model);
    }
    used.servo_rad = log.servo_rad;
    g.has_servo = true;
  }
  const bool has_servo_rate = g.has_servo && log.servo_rate_rad_s.dims() >= 2 && !log.servo_rate_rad_s.empty();
  if (has_servo_rate) used.servo_rate_rad_s = log.servo_rate_rad_s;
  if (!log.battery_v.empty()) {
    used.battery_v = log.battery_v;
    g.has_voltage = true;
  }
  // Each signal's dropouts at its own rate (PX4 logs actuator_outputs at 10 Hz, the IMU at
  // 200-1000 Hz, the land detector at 1 Hz).
  AlignOptions align = FitAlignment(o.rate_hz);
  align.auxiliary = {&LogSeries::mode, &LogSeries::position_m};
  g.a = AlignLog(used, align);
  for (const SignalTiming& timing : g.a.timing) {
    if (timing.median_interval_s > 2.0 / o.rate_hz) {
      g.notes.push_back(std::string(timing.name) + " at " + Num(1.0 / timing.median_interval_s) + " Hz, interpolated");
    }
  }
  const std::size_t n = g.a.t_s.size();
  g.nominal_voltage_v = robot.battery.nominal_voltage_v;
  g.rotor_speed_quadratic = robot.rotors.thrust_curve_quadratic;
  SetVoltageExponent(g, robot.rotors.thrust_voltage_exponent);
  g.thrust_terms.resize(n * 2 * g.rotors);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Index kk = static_cast<Eigen::Index>(k);
    for (std::size_t i = 0; i < g.rotors; ++i) {
      const double u = g.a.series.motor_cmd.values(kk, static_cast<Eigen::Index>(i));
      g.thrust_terms[(k * g.rotors + i) * 2] = u;
      g.thrust_terms[(k * g.rotors + i) * 2 + 1] = u * u;
    }
  }
  g.phases = DetectFlightPhases(g.a, PriorCollectiveThrust(g, robot), robot.body.mass_kg, o.phases);
  g.air_prefix.assign(g.phases.phase.size() + 1, 0);
  for (std::size_t k = 0; k < g.phases.phase.size(); ++k) {
    g.air_prefix[k + 1] = g.air_prefix[k] + (g.phases.phase[k] == FlightPhase::kAir ? 1 : 0);
  }
  FillGridTerms(o, &g);
  SetRotorMomentum(robot, has_servo_rate, &g);
  return g;
}

// Delays of the gyro and the accelerometer behind the commands, in grid samples (negative:
// the sensor's samples are stamped early).
struct Delays {
  int gyro = 0;
  int accel = 0;
};

// The in-air samples with the sensors delayed: the gyro's sample k + d_g and the
// accelerometer's k + d_a are what they measured at the instant of the commands and servo
// angles of sample k.
// With stride > 1, the samples k kept are those with (k + anchor) % stride == 0: a search
// that compares delays anchors on a sensor's delay, so that every candidate sees the same
// samples of that sensor (its noise), not a shifted subset.
// The grid points k whose readings [k + lo, k + hi] are all in the air, past the lag's
// warm-up, kept when (k + anchor) % stride == 0; *seen counts them before the thinning.
std::vector<std::size_t> InAirSamples(const Grid& g, const AerialFitOptions& o, Delays delay, std::size_t stride,
                                      int anchor, std::size_t* seen) {
  const AlignedLog& a = g.a;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(a.t_s.size());
  const int N = o.derivative_half_width;
  // The thrust lag starts from the first command's steady thrust; its error has died out
  // after kLagWarmUp_s (5 tau_m at the search's largest tau_m, 0.2 s).
  const std::ptrdiff_t warm_up = static_cast<std::ptrdiff_t>(std::ceil(kLagWarmUp_s * o.rate_hz));
  // Sample k needs the commands k - N .. k + N (the torque side's average), the
  // accelerometer's k + d_a +- N and the gyro's derivative window [k + d_g - N, k + d_g + N]
  // in the air: all of [k + lo, k + hi], counted with the grid's prefix sum of in-air points.
  const std::ptrdiff_t lo = std::min({0, delay.gyro, delay.accel}) - N;
  const std::ptrdiff_t hi = std::max({0, delay.gyro, delay.accel}) + N;
  const std::vector<std::size_t>& prefix = g.air_prefix;
  const std::size_t width = static_cast<std::size_t>(hi - lo + 1);
  std::vector<std::size_t> keep;
  keep.reserve(static_cast<std::size_t>(n) / stride + 1);
  *seen = 0;
  for (std::ptrdiff_t k = std::max(-lo, warm_up); k + hi < n; ++k) {
    if (prefix[static_cast<std::size_t>(k + hi + 1)] - prefix[static_cast<std::size_t>(k + lo)] != width) continue;
    ++*seen;
    const std::ptrdiff_t st = static_cast<std::ptrdiff_t>(stride);
    if (((k + anchor) % st + st) % st == 0) keep.push_back(static_cast<std::size_t>(k));
  }
  return keep;
}

// The measurements of sample k with the sensors delayed; the wrench terms are left to
// ApplyLag. wdot_denominator: dt sum_j j^2 of the gyro derivative.
Sample ReadSample(const Grid& g, const AerialFitOptions& o, Delays delay, std::size_t k, double wdot_denominator,
                  const std::vector<double>& weights) {
  const AlignedLog& a = g.a;
  const int N = o.derivative_half_width;
  Sample s{};
  const Eigen::Index kk = static_cast<Eigen::Index>(k);
  const Eigen::Index kg = kk + delay.gyro, ka = kk + delay.accel;
  for (int c = 0; c < 3; ++c) {
    s.f[c] = a.series.accel_mps2.values(ka, c);
    s.w[c] = a.series.gyro_rad_s.values(kg, c);
  }
  s.payload_kg = 0.0;
  for (const PayloadChange& change : o.payload_changes) {
    if (a.t_s[static_cast<std::size_t>(ka)] >= change.t_s) s.payload_kg += change.mass_kg;
  }
  for (int c = 0; c < 3; ++c) {
    double acc = 0.0;
    for (int j = -N; j <= N; ++j) acc += j * a.series.gyro_rad_s.values(kg + j, c);
    s.wdot[c] = acc / wdot_denominator;
  }
  // The gyroscopic term's products, averaged over the derivative's window.
  for (int j = -N; j <= N; ++j) {
    const double c = weights[static_cast<std::size_t>(j + N)];
    const auto w = a.series.gyro_rad_s.values.row(kg + j);
    s.ww[0] += c * w[1] * w[2];
    s.ww[1] += c * w[2] * w[0];
    s.ww[2] += c * w[0] * w[1];
  }
  if (g.has_velocity) {
    // The navigation estimate, like the servo angle, is taken as sampled with the IMU.
    for (int c = 0; c < 3; ++c) s.v_B[c] = g.v_B[3 * static_cast<std::size_t>(ka) + static_cast<std::size_t>(c)];
  }
  return s;
}

// The in-air samples with the sensors delayed: the gyro's sample k + d_g and the
// accelerometer's k + d_a are what they measured at the instant of the commands and servo
// angles of sample k.
// With stride > 1, the samples k kept are those with (k + anchor) % stride == 0: a search
// that compares delays anchors on a sensor's delay, so that every candidate sees the same
// samples of that sensor (its noise), not a shifted subset.
// averaged: the torque side over the derivative's window; false: at the sample alone.
Prepared Prepare(const Grid& g, const AerialFitOptions& o, Delays delay, std::size_t stride = 1, int anchor = 0,
                 bool averaged = true) {
  Prepared out;
  out.grid = &g;
  out.voltage_shift = delay.gyro;
  out.accel_shift = delay.accel;
  out.torque_weights = averaged ? &g.torque_weights : &g.point_weights;
  out.dt_s = 1.0 / o.rate_hz;
  double sum_j2 = 0.0;
  for (int j = -o.derivative_half_width; j <= o.derivative_half_width; ++j) sum_j2 += j * j;
  std::size_t seen = 0;
  const std::vector<std::size_t> keep = InAirSamples(g, o, delay, stride, anchor, &seen);
  out.samples.reserve(keep.size());
  out.index.reserve(keep.size());
  for (std::size_t k : keep) {
    out.samples.push_back(ReadSample(g, o, delay, k, sum_j2 * out.dt_s, *out.torque_weights));
    out.index.push_back(k);
  }
  out.air_time_s = static_cast<double>(seen) * out.dt_s;
  return out;
}

// Every stride-th sample of p (the lag still runs over the whole grid).
Prepared Subsample(const Prepared& p, std::size_t stride) {
  if (stride <= 1) return p;
  Prepared q = p;  // everything but the samples, which are taken below
  q.samples.clear();
  q.index.clear();
  q.samples.reserve(p.samples.size() / stride + 1);
  q.index.reserve(p.samples.size() / stride + 1);
  for (std::size_t k = 0; k < p.samples.size(); k += stride) {
    q.samples.push_back(p.samples[k]);
    q.index.push_back(p.index[k]);
  }
  return q;
}

// Grid point q's share of q = dh_r/dt + w x h_r (AerialSample::hr), read at the gyro's
// index kg: `derivative` (the gyro filter's weight of the point) times h_r, `average`
// (the torque side's weight) times w x h_p, and `interval` (the filter kernel's weight of
// the step from kg - 1 to kg) times the assemblies' w x h_a over that step
// (Grid::assembly_terms). h_p, the propellers' spin, from the rotor speeds
// n_i = sqrt((1 - k) l1_i + k l2_i) of `lag` (the commands' point) and the basis `b`.
void AddRotorMomentum(const Grid& g, std::size_t kg, const double* lag, const double* b, double average,
                      double derivative, double interval, double* hr) {
  const double* assembly = &g.assembly_terms[4 * kg];
  double h_p[3] = {0.0, 0.0, 0.0};
  if (g.spin_momentum_n_m_s > 0.0) {
    const double k_speed = g.rotor_speed_quadratic;
    for (std::size_t i = 0; i < g.rotors; ++i, b += 9) {
      const double n_i = std::sqrt(std::max(0.0, (1.0 - k_speed) * lag[2 * i] + k_speed * lag[2 * i + 1]));
      const double m = g.spin_momentum_n_m_s * n_i;
      for (int a = 0; a < 3; ++a) h_p[a] += m * b[6 + a];  // s_i t_i
    }
    const Eigen::MatrixXd& gyro = g.a.series.gyro_rad_s.values;
    const Eigen::Index k = static_cast<Eigen::Index>(kg);
    const double w[3] = {gyro(k, 0), gyro(k, 1), gyro(k, 2)};
    hr[0] += derivative * h_p[0] + average * (w[1] * h_p[2] - w[2] * h_p[1]);
    hr[1] += derivative * h_p[1] + average * (w[2] * h_p[0] - w[0] * h_p[2]);
    hr[2] += derivative * h_p[2] + average * (w[0] * h_p[1] - w[1] * h_p[0]);
  }
  hr[1] += derivative * assembly[0];
  for (int a = 0; a < 3; ++a) hr[a] += interval * assembly[1 + a];
}

// Sample s's wrench terms from the lags of the grid points s.k - N .. s.k + N (ring: the
// last 2N + 1 lag vectors, grid point q at q % (2N + 1)): the force side's a1, a2, rd_e at
// k, the torque side's averaged with the grid's torque weights.
void FillWrenchTerms(const Prepared& p, std::size_t k, const std::vector<double>& ring, Sample* s) {
  const Grid& g = *p.grid;
  const std::size_t nt = 2 * g.rotors;
  const std::vector<double>& weights = *p.torque_weights;
  const std::size_t width = weights.size();
  const std::ptrdiff_t N = static_cast<std::ptrdiff_t>(width / 2);
  const double k_speed = g.rotor_speed_quadratic;
  double* zeroed[] = {s->a1, s->a2, s->m1, s->m2, s->s1, s->s2, s->t_a1, s->t_a2, s->rd_e, s->rd_g, s->rd_h, s->t_rd_e,
                      s->hr};
  for (double* v : zeroed) v[0] = v[1] = v[2] = 0.0;
  // The gyro derivative's weights j / (dt sum_j j^2), for dh_r/dt.
  double sum_j2 = 0.0;
  for (std::ptrdiff_t j = 1; j <= N; ++j) sum_j2 += 2.0 * static_cast<double>(j * j);
  const double derivative_scale = 1.0 / (p.dt_s * sum_j2);
  for (std::ptrdiff_t j = -N; j <= N; ++j) {
    const std::size_t q = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(k) + j);
    const double c = weights[static_cast<std::size_t>(j + N)];
    const double* lag = &ring[(q % width) * nt];
    const double* b = &g.rotor_basis[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(q) + p.voltage_shift) * g.rotors * 9];
    Eigen::Vector3d v_B = Eigen::Vector3d::Zero();
    if (g.has_velocity) {
      const double* v = &g.v_B[3 * static_cast<std::size_t>(static_cast<std::ptrdiff_t>(q) + p.accel_shift)];
      v_B = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    double interval = 0.0;  // the derivative kernel's weight of the interval (q - 1, q)
    if (j > -N) {
      const std::ptrdiff_t m = j >= 1 ? j : 1 - j;
      for (std::ptrdiff_t i = m; i <= N; ++i) interval += static_cast<double>(i);
      interval /= sum_j2;
    }
    if (g.rotor_momentum) AddRotorMomentum(g, q + static_cast<std::size_t>(p.voltage_shift), lag, b, c,
                                           static_cast<double>(j) * derivative_scale, interval, s->hr);
    for (std::size_t i = 0; i < g.rotors; ++i, b += 9) {
      const double l1 = lag[2 * i], l2 = lag[2 * i + 1];
      for (int a = 0; a < 3; ++a) {
        if (j == 0) {
          s->a1[a] += l1 * b[a];
          s->a2[a] += l2 * b[a];
        }
        s->t_a1[a] += c * l1 * b[a];
        s->t_a2[a] += c * l2 * b[a];
        s->m1[a] += c * l1 * b[3 + a];
        s->m2[a] += c * l2 * b[3 + a];
        s->s1[a] += c * l1 * b[6 + a];
        s->s2[a] += c * l2 * b[6 + a];
      }
      if (!g.has_velocity) continue;
      // Rotor drag: n_i v_i, n_i p_i x v_i, n_i t_i x v_B.
      const double n_i = std::sqrt(std::max(0.0, (1.0 - k_speed) * l1 + k_speed * l2));
      const Eigen::Vector3d t(b[0], b[1], b[2]);
      const Eigen::Vector3d v_disc = n_i * (v_B - t * t.dot(v_B));
      const Eigen::Vector3d g_i = g.airframe.rotors[i].position_m.cross(v_disc);
      const Eigen::Vector3d h_i = n_i * t.cross(v_B);
      for (int a = 0; a < 3; ++a) {
        if (j == 0) s->rd_e[a] += v_disc[a];
        s->t_rd_e[a] += c * v_disc[a];
        s->rd_g[a] += c * g_i[a];
        s->rd_h[a] += c * h_i[a];
      }
    }
  }
}

// The lagged thrust terms for time constant tau (exact discretisation of the first-order
// lag with the command held over each step), summed into each sample's wrench terms.
void ApplyLag(Prepared& p, double tau_s) {
  const Grid& g = *p.grid;
  const std::size_t nt = 2 * g.rotors;
  const std::size_t n = g.thrust_terms.size() / std::max<std::size_t>(nt, 1);
  const std::size_t width = g.torque_weights.size();
  const std::size_t N = width / 2;
  const double alpha = 1.0 - std::exp(-p.dt_s / tau_s);
  auto scale = [&](std::size_t k) {
    const std::ptrdiff_t j = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(k) + p.voltage_shift, 0,
                                                        static_cast<std::ptrdiff_t>(n) - 1);
    return g.voltage_scale[static_cast<std::size_t>(j)];
  };
  std::vector<double> lag(nt), ring(width * nt);
  for (std::size_t c = 0; c < nt; ++c) lag[c] = scale(0) * g.thrust_terms[c];
  std::size_t next = 0;
  for (std::size_t k = 0; k < n && next < p.index.size(); ++k) {
    if (k > 0) {
      const double* prev = &g.thrust_terms[(k - 1) * nt];
      const double sv = scale(k - 1);
      for (std::size_t c = 0; c < nt; ++c) lag[c] += alpha * (sv * prev[c] - lag[c]);
    }
    std::copy(lag.begin(), lag.end(), ring.begin() + static_cast<std::ptrdiff_t>((k % width) * nt));
    // The samples whose window ends here (InAirSamples keeps k - N >= 0 and k + N < n).
    while (next < p.index.size() && p.index[next] + N == k) {
      FillWrenchTerms(p, p.index[next], ring, &p.samples[next]);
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
  const double floor[kParamCount] = {1.0, 0.1, 0.005, 1e-3, 1e-3, 1e-3, 0.01, 0.01, 0.05, 0.01, 0.001, 0.1};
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
  const double zero[kParamCount] = {};
  for (std::size_t k = 0; k < p.samples.size(); ++k) {
    EvaluateAerialResidual(p.samples[k], fixed, zero, bias.data(), out.r[k].data(), nullptr);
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

std::array<double, kParamCount> ValuesOf(const Fixed& fixed, const std::array<double, kParamCount>& z) {
  std::array<double, kParamCount> v{};
  for (int j = 0; j < kParamCount; ++j) v[j] = fixed.prior[j] + fixed.scale[j] * z[j];
  return v;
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
  // `start`: the normalised unknowns to start from (a warm start), zero (the prior) if null.
  Problem(const Prepared& p, const Fixed& fixed, const std::vector<bool>& free,
          const std::array<double, kParamCount>* start = nullptr)
      : fixed_(fixed), free_(free) {
    z_.fill(0.0);
    if (start != nullptr) {
      for (int j = 0; j < kParamCount; ++j) z_[j] = free_[j] ? (*start)[j] : 0.0;
    }
    bias_ = MeanForceResidual(p, fixed, ValuesOf(fixed, z_));
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(po);
    loss_ = std::make_unique<ceres::HuberLoss>(3.0);
    rotor_drag_ = free_[kRotorDrag] || free_[kRotorDragMoment];
    for (const Sample& sample : p.samples) {
      ceres::CostFunction* cost = NewAerialCost(&sample, &fixed_, rotor_drag_, fixed_.analytic_derivatives);
      if (rotor_drag_) {
        problem_->AddResidualBlock(cost, loss_.get(), &z_[kMaxThrust],
                                   &z_[kQuadratic], &z_[kDragTorque], &z_[kJx], &z_[kJy], &z_[kJz], &z_[kHeight],
                                   &z_[kComX], &z_[kDrag], &z_[kRotorDrag], &z_[kRotorDragMoment], &z_[kMass],
                                   bias_.data());
      } else {
        problem_->AddResidualBlock(cost, loss_.get(), &z_[kMaxThrust],
                                   &z_[kQuadratic], &z_[kDragTorque], &z_[kJx], &z_[kJy], &z_[kJz], &z_[kHeight],
                                   &z_[kComX], &z_[kDrag], &z_[kMass], bias_.data());
      }
      ++residual_blocks_;
    }
    for (int j = 0; j < kParamCount; ++j) {
      if (!free_[j] && InProblem(j)) problem_->SetParameterBlockConstant(&z_[j]);
    }
    // Inertias and the thrust scale stay positive.
    for (int j : {kMaxThrust, kJx, kJy, kJz, kMass}) {
      if (free_[j]) problem_->SetParameterLowerBound(&z_[j], 0, -0.9);
    }
  }

  Solve Run(int max_iterations) {
    ceres::Solver::Options so;
    // Normal equations: a tall, well-scaled Jacobian (6 n x at most 15, the unknowns
    // normalised); forming J^T J costs half the QR.
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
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
    // DENSE_SVD: a tall Jacobian of about 12 columns; 4x faster here than SPARSE_QR.
    // Rank deficiency is caught by the condition-number test (Compute returns false).
    co.algorithm_type = ceres::DENSE_SVD;
    co.min_reciprocal_condition_number = 1e-14;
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
  // Whether parameter j is a block of the problem (the rotor drag's only when fitted).
  bool InProblem(int j) const { return rotor_drag_ || (j != kRotorDrag && j != kRotorDragMoment); }

  // Holds the accelerometer bias (a solve on the angular acceleration alone).
  void HoldBias() { problem_->SetParameterBlockConstant(bias_.data()); }

  // Puts the unknowns at a solution (found on another sample set).
  void SetState(const std::array<double, kParamCount>& z, const std::array<double, 3>& bias) {
    z_ = z;
    bias_ = bias;
  }

 private:
  Fixed fixed_;
  std::vector<bool> free_;
  std::array<double, kParamCount> z_{};
  std::array<double, 3> bias_{};
  std::unique_ptr<ceres::HuberLoss> loss_;
  std::unique_ptr<ceres::Problem> problem_;
  std::size_t residual_blocks_ = 0;
  bool rotor_drag_ = false;
};

// Floors of the identifiability references: a parameter's 1-sigma is judged against its
// estimate, or, where the estimate may be near zero, against a magnitude the airframe
// makes physical (the prior never enters, so neither its value nor the units do):
//   F_max: a tenth of the hover thrust per rotor; k: 0.5 (half its range [0, 1]);
//   c_q: 2 % of the propeller diameter (torque/thrust ratios of propellers are 4-8 % of
//   it); J: a tenth of m l^2 (l the mean hub distance from the centre); H, c_x: l / 10;
//   c_d: the drag that costs 0.5 % of the weight at 1 m/s; the mass: a tenth of it.
std::array<double, kParamCount> ReferenceFloors(const Airframe& airframe, const robot::Robot& r) {
  double arm = 0.0;
  for (const RotorLayout& rotor : airframe.rotors) arm += rotor.position_m.head<2>().norm();
  arm = std::max(arm / std::max<std::size_t>(1, airframe.rotors.size()), 0.01);
  const double m = r.body.mass_kg, weight = m * robot::kGravity;
  const double n = static_cast<double>(std::max<std::size_t>(1, airframe.rotors.size()));
  const double inertia = 0.1 * m * arm * arm;
  return {0.1 * weight / n, 0.5, 0.02 * r.rotors.diameter_m, inertia, inertia, inertia,
          0.1 * arm, 0.1 * arm, 0.005 * weight, 0.005 * weight / n, 0.0005 * weight * arm / n, 0.1 * m};
}

Fixed MakeFixed(const Prepared& p, const robot::Robot& prior) {
  Fixed fixed;
  fixed.mass_kg = prior.body.mass_kg;
  fixed.prior = PriorValues(prior);
  fixed.scale = Scales(prior, fixed.prior);
  fixed.floor = ReferenceFloors(p.grid->airframe, prior);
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
                       const std::array<double, 3>& bias) {
  const Residuals r = Evaluate(p, fixed, values, bias);
  const std::size_t n = r.r.size();
  double worst = 1.0;
  for (int c = 0; c < (fixed.torque_unused ? 3 : 6); ++c) {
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

// The better inner point after `steps` golden-section shrinkings of [lo, hi] (a tie
// keeps the upper side).
template <class Cost>
double GoldenSectionMinimum(Cost& cost, double lo, double hi, int steps) {
  dynamics::GoldenSectionRule rule;
  rule.max_steps = steps;
  rule.tie_keeps_lower = false;
  return dynamics::GoldenSection(cost, lo, hi, rule).BetterInner();
}

// Which residuals a search solve weighs: both groups, or one of them (the other divided by
// a huge sigma, the unknowns only it sees held), since the per-sensor delay walk compares
// one sensor's residuals only.
enum class Group { kBoth, kForce, kTorque };

// Where a search of tau_m looks.
enum class TauBracket {
  kWhole,      // [2 ms, 200 ms], tau_search_steps golden-section steps
  kNearDelay,  // a factor 2 either side of the start, 4 steps fewer: the best tau moves a
               // few % from one delay to the next
  kNearWalk,   // a factor 1.35 either side, 7 steps fewer: the per-sensor walk
};

// The vertex of the parabola through three points (x, f), when it opens upwards and lies
// strictly between them.
bool ParabolaVertex(const std::pair<double, double>& a, const std::pair<double, double>& b,
                    const std::pair<double, double>& c, double* vertex) {
  const auto [xa, fa] = a;
  const auto [xb, fb] = b;
  const auto [xc, fc] = c;
  const double den = (xa - xb) * (xa - xc) * (xb - xc);
  const double A = (xc * (fb - fa) + xb * (fa - fc) + xa * (fc - fb)) / den;
  const double B = (xc * xc * (fa - fb) + xb * xb * (fc - fa) + xa * xa * (fb - fc)) / den;
  if (!(A > 0 && std::isfinite(A) && std::isfinite(B))) return false;
  *vertex = -B / (2 * A);
  return *vertex > std::min({xa, xb, xc}) && *vertex < std::max({xa, xb, xc});
}

// A parameter estimated from the profile of the re-solved cost C(x) = 1/2 sum r^2 (the
// other parameters follow it) at x and x +- h: one Newton step from the parabola through
// the three refines x (moved at most 2 h), and sigma^2 = s^2 / C'' with s^2 = 2 C / (n - p),
// n the residuals of the profile's samples (6 each), p the unknowns solved with x.
struct ProfileEstimate {
  double value = 0.0;
  double sigma = 0.0;
  bool curved = false;  // C'' > 0: sigma holds
};

// cost(x): the mean solved cost per sample; n_samples: the samples it is solved on;
// extra_unknowns: those solved beside the kParamCount parameters.
template <class Cost>
ProfileEstimate Profile(Cost&& cost, double x, double h, double n_samples, int extra_unknowns) {
  ProfileEstimate out;
  out.value = x;
  const double cm = cost(x - h), cp = cost(x + h), c0 = cost(x);
  const double curvature = (cp - 2 * c0 + cm) / (h * h) * n_samples;
  const double s2 = 2.0 * c0 * n_samples / (6.0 * n_samples - kParamCount - extra_unknowns);
  if (curvature > 0 && std::isfinite(curvature)) {
    const double step = -0.5 * h * (cp - cm) / (cp - 2 * c0 + cm);
    if (std::abs(step) <= 2 * h) out.value += step;
    out.sigma = std::sqrt(s2 / curvature);
    out.curved = true;
  }
  return out;
}

// A parameter fitted outside the Ceres solve (tau_m, the voltage exponent).
struct ScalarEstimate {
  double value = 0.0;
  double sigma = 0.0;  // before the correlation-time scaling
  bool identifiable = false;
  std::string note;    // why it was not fitted, for the summary
};

// The searches of the sensor delays and of the motor lag and the profiles of tau_m and of
// the voltage exponent: solves of the fit on thinned sample sets, each starting where the
// previous one ended (neighbouring (d, tau) have nearly the same optimum, so a solve takes
// 1-3 iterations instead of 5-10). The grid's voltage factor is set per trial.
class LagSearch {
 public:
  LagSearch(Grid& grid, const AerialFitOptions& options, const Fixed& fixed, const std::vector<bool>& free,
            std::size_t search_stride)
      : grid_(grid), options_(options), search_stride_(search_stride) {
    fixed_[kBothIndex] = fixed_[kForceIndex] = fixed_[kTorqueIndex] = fixed;
    fixed_[kForceIndex].sigma_w = 1e12;
    fixed_[kTorqueIndex].sigma_f = 1e12;
    free_[kBothIndex] = free_[kForceIndex] = free_[kTorqueIndex] = free;
    for (int j : {kDragTorque, kJx, kJy, kJz, kHeight, kComX, kRotorDragMoment}) free_[kForceIndex][j] = false;
    free_[kTorqueIndex][kDrag] = false;
    free_[kTorqueIndex][kRotorDrag] = false;
    free_[kTorqueIndex][kMass] = false;
  }

  // The normalised unknowns the last converged solve ended at.
  std::array<double, kParamCount>& warm() { return warm_; }

  // Mean solved cost per sample of q at motor time constant tau_s, of `group`'s residuals.
  double MeanCost(Prepared& q, double tau_s, Group group) {
    ApplyLag(q, tau_s);
    const int g = Index(group);
    Problem prob(q, fixed_[g], free_[g], &warm_);
    if (group == Group::kTorque) prob.HoldBias();
    const Solve s = prob.Run(20);
    if (s.converged) warm_ = s.z;
    return s.cost / static_cast<double>(prob.residual_blocks());
  }

  // The sensor delays and tau_m (tau_m stays at *tau without the lag search).
  void FindDelaysAndLag(Delays* delay, double* tau) {
    const int max_delay = static_cast<int>(std::floor(options_.max_sensor_delay_s * options_.rate_hz + 1e-9));
    if (max_delay <= 0) {
      if (options_.fit_motor_time_constant) SearchTau(*delay, TauBracket::kWhole, Group::kBoth, tau);
      return;
    }
    JointDelay(max_delay, delay, tau);
    const Delays stage_one = *delay;
    const int min_delay = -1;
    WalkSensorDelay(&Delays::accel, Group::kForce, min_delay, max_delay, *tau, delay);
    WalkSensorDelay(&Delays::gyro, Group::kTorque, min_delay, max_delay, *tau, delay);
    // Moved in the walk: tau again with both groups at the final delays.
    if (delay->gyro != stage_one.gyro || delay->accel != stage_one.accel) {
      CostAt(*delay, TauBracket::kNearWalk, Group::kBoth, tau);
    }
  }

  // The battery-voltage exponent e of the thrust curve at tau_s on p: the re-solved cost
  // over e in [0, 4] (golden section, 12 steps), then its profile at e and e +- 0.1. Only
  // when the in-air voltage spans at least kMinVoltageSpread: the sag under load alone
  // follows the command, which the curve's shape k also explains. Leaves the grid's
  // voltage factor at the exponent returned.
  ScalarEstimate FitVoltageExponent(const Prepared& p, double tau_s, double prior_exponent) {
    ScalarEstimate out;
    out.value = prior_exponent;
    if (!options_.fit_voltage_exponent || !grid_.has_voltage) {
      if (!grid_.has_voltage) out.note = "no battery voltage: voltage exponent held";
      return out;
    }
    const double spread = VoltageSpread(p);
    if (spread >= kMinVoltageSpread) {
      Prepared q = ProfileSet(p);
      auto cost = [&](double e) {
        SetVoltageExponent(grid_, e);
        return MeanCost(q, tau_s, Group::kBoth);
      };
      const double searched = GoldenSectionMinimum(cost, 0.0, 4.0, 12);
      const ProfileEstimate e = Profile(cost, searched, 0.1, static_cast<double>(q.samples.size()), 5);
      out.sigma = e.sigma;
      out.identifiable = e.curved && e.sigma < kMaxRelativeSigma * std::max(std::abs(e.value), 1.0) &&
                         e.value > 0.01 && e.value < 3.99;
      if (out.identifiable) out.value = e.value;
    } else {
      out.note = "battery voltage spans " + Num(100 * spread) + " % in the air (under " +
                 Num(100 * kMinVoltageSpread) + " %): voltage exponent held";
    }
    SetVoltageExponent(grid_, out.value);
    return out;
  }

  // tau_m refined by its profile at tau_s and tau_s +- 5 % (the golden section stops at
  // about 1 % of it); held at the prior when not identifiable.
  ScalarEstimate ProfileLag(const Prepared& p, double tau_s, double prior_tau_s) {
    ScalarEstimate out;
    out.value = tau_s;
    if (!options_.fit_motor_time_constant) return out;
    Prepared q = ProfileSet(p);
    const ProfileEstimate t = Profile([&](double x) { return MeanCost(q, x, Group::kBoth); }, tau_s, 0.05 * tau_s,
                                      static_cast<double>(q.samples.size()), 4);
    out.sigma = t.sigma;
    out.identifiable = t.curved && t.sigma < kMaxRelativeSigma * t.value && t.value > 0.0021 && t.value < 0.199;
    out.value = out.identifiable ? t.value : prior_tau_s;
    return out;
  }

 private:
  static constexpr int kBothIndex = 0, kForceIndex = 1, kTorqueIndex = 2;
  static int Index(Group g) { return g == Group::kForce ? kForceIndex : g == Group::kTorque ? kTorqueIndex : kBothIndex; }

  // The samples of a search solve, anchored on the accelerometer's delay (the gyro's in
  // the gyro walk), with the torque side at the sample alone: averaged, the delay/tau_m
  // ridge is flatter still, and on the project simulator's own log the search ends one
  // sample early with tau_m 7 % long.
  Prepared SearchSet(Delays d, Group group) const {
    return Prepare(grid_, options_, d, search_stride_, group == Group::kTorque ? d.gyro : d.accel,
                   /*averaged=*/false);
  }

  // The profiles' samples: up to about 4 max_search_samples of p.
  Prepared ProfileSet(const Prepared& p) const { return Subsample(p, std::max<std::size_t>(1, search_stride_ / 4)); }

  double VoltageSpread(const Prepared& p) const {
    double v_min = 1e300, v_max = 0.0;
    for (std::size_t k : p.index) {
      const double v = grid_.a.series.battery_v.values(static_cast<Eigen::Index>(k), 0);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    return v_max / v_min - 1.0;
  }

  // Golden-section search of the solved cost over log(tau) at delays d, from *best_tau
  // for the narrow brackets; returns the cost at the best tau, in *best_tau. The golden
  // section stops at about 1 % of tau, where the cost still differs by as much as it does
  // between neighbouring delays: one more solve at the vertex of the parabola through the
  // three best points.
  double SearchTau(Delays d, TauBracket bracket, Group group, double* best_tau) {
    Prepared q = SearchSet(d, group);
    std::vector<std::pair<double, double>> tried;  // (log tau, cost)
    auto cost = [&](double log_t) {
      const double c = MeanCost(q, std::exp(log_t), group);
      tried.emplace_back(log_t, c);
      return c;
    };
    double lo = std::log(0.002), hi = std::log(0.2);
    int steps = options_.tau_search_steps;
    if (bracket != TauBracket::kWhole) {
      const double half = bracket == TauBracket::kNearDelay ? 0.7 : 0.3;
      lo = std::max(lo, std::log(*best_tau) - half);
      hi = std::min(hi, std::log(*best_tau) + half);
      steps = std::max(1, steps - (bracket == TauBracket::kNearDelay ? 4 : 7));
    }
    GoldenSectionMinimum(cost, lo, hi, steps);  // the best points are in `tried`
    std::sort(tried.begin(), tried.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    double best_x = tried[0].first, best_c = tried[0].second;
    double vertex = 0.0;
    if (tried.size() >= 3 && ParabolaVertex(tried[0], tried[1], tried[2], &vertex)) {
      const double c = cost(vertex);
      if (c < best_c) {
        best_c = c;
        best_x = vertex;
      }
    }
    *best_tau = std::exp(best_x);
    return best_c;
  }

  // The cost at delays d: with the lag search, at the best tau near *tau (into *tau); else
  // at *tau.
  double CostAt(Delays d, TauBracket bracket, Group group, double* tau) {
    if (options_.fit_motor_time_constant) return SearchTau(d, bracket, group, tau);
    Prepared q = SearchSet(d, group);
    return MeanCost(q, *tau, group);
  }

  // One delay d for both sensors and the motor lag, searched jointly (they trade off along
  // a ridge): the best tau for d = 0, 1, 2, ... while the cost keeps falling. The ridge is
  // flat: on the project simulator's log the specific force's RMS differs by 0.03 %
  // between the true delay (one sample, tau_m exact) and one sample less (tau_m +7 %), so
  // each candidate is solved on the same sensor samples (anchored), not a shifted subset
  // whose noise differs by more than that.
  void JointDelay(int max_delay, Delays* delay, double* tau) {
    double best = 1e300;
    for (int d = 0; d <= max_delay; ++d) {
      double t = *tau;
      const double c = CostAt({d, d}, d > 0 ? TauBracket::kNearDelay : TauBracket::kWhole, Group::kBoth, &t);
      if (c >= best) break;
      best = c;
      *delay = {d, d};
      *tau = t;
    }
  }

  // One sensor's own delay (a logger may stamp them differently), judged by its own
  // residual group on its own fixed samples, walking from *delay while the cost falls,
  // down to min_delay (a sample stamped one step late); tau is re-searched near tau_s at
  // each trial (at a fixed tau, the ridge hides the better pair).
  void WalkSensorDelay(int Delays::*which, Group group, int min_delay, int max_delay, double tau_s, Delays* delay) {
    double group_tau = tau_s;
    double group_best = CostAt(*delay, TauBracket::kNearWalk, group, &group_tau);
    const int start = (*delay).*which;
    for (int step : {-1, 1}) {
      if ((*delay).*which != start) break;  // moved down: up is worse
      while ((*delay).*which + step >= min_delay && (*delay).*which + step <= max_delay) {
        Delays trial = *delay;
        trial.*which += step;
        double t = group_tau;
        const double c = CostAt(trial, TauBracket::kNearWalk, group, &t);
        if (c >= group_best) break;
        group_best = c;
        *delay = trial;
        group_tau = t;
      }
    }
  }

  Grid& grid_;
  const AerialFitOptions& options_;
  std::size_t search_stride_;
  Fixed fixed_[3];               // the normalisation of each group
  std::vector<bool> free_[3];    // the unknowns each group's solves leave free
  std::array<double, kParamCount> warm_{};
};

// The final solve, and the variances of the free z_j (s^2 tau_int (J^T J)^-1).
struct FinalSolve {
  Solve s;
  std::array<double, kParamCount> var{};
  double corr_time = 1.0;
  std::array<std::string, kParamCount> reason{};  // why a parameter was held
};

std::vector<int> FreeIndices(const std::vector<bool>& free) {
  std::vector<int> map;
  for (int j = 0; j < kParamCount; ++j) {
    if (free[j]) map.push_back(j);
  }
  return map;
}

// What parameter j's 1-sigma is judged against at value v: |v|, at least its floor.
double Reference(const Fixed& fixed, int j, double v) { return std::max(std::abs(v), fixed.floor[j]); }

// The free parameter the Jacobian cannot tell from the others: the normalised Fisher
// information D J^T J D (D = reference / scale: the information about each parameter's
// relative change; the accelerometer bias in units of 1 m/s^2) has an eigenvalue under
// 1e-9 of its largest; the largest entry of that eigenvector; -1 when none. *with: the
// other parameters of that eigenvector (those it cannot be told from).
int RankDeficientParameter(const Eigen::MatrixXd& info_z, const std::vector<int>& map, const Fixed& fixed,
                           const std::array<double, kParamCount>& values, std::string* with) {
  Eigen::VectorXd d = Eigen::VectorXd::Ones(info_z.rows());
  for (std::size_t c = 0; c < map.size(); ++c) {
    d[static_cast<Eigen::Index>(c)] = Reference(fixed, map[c], values[map[c]]) / fixed.scale[map[c]];
  }
  const Eigen::MatrixXd info = d.asDiagonal() * info_z * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(info);
  const double max_ev = eig.eigenvalues().maxCoeff();
  if (!(eig.eigenvalues().minCoeff() < 1e-9 * max_ev)) return -1;
  const Eigen::VectorXd v = eig.eigenvectors().col(0);
  int drop = -1;
  double best = 0.0;
  for (std::size_t c = 0; c < map.size(); ++c) {
    if (std::abs(v[static_cast<Eigen::Index>(c)]) > best) {
      best = std::abs(v[static_cast<Eigen::Index>(c)]);
      drop = map[c];
    }
  }
  with->clear();
  for (std::size_t c = 0; c < map.size(); ++c) {
    if (map[c] != drop && std::abs(v[static_cast<Eigen::Index>(c)]) > 0.3 * best) {
      *with += (with->empty() ? "" : ", ") + std::string(kKeys[map[c]]);
    }
  }
  return drop;
}

// The free parameter with the least information (the diagonal of J^T J).
int LeastInformedParameter(const Eigen::MatrixXd& info, const std::vector<int>& map) {
  int drop = -1;
  double least = 1e300;
  for (std::size_t c = 0; c < map.size(); ++c) {
    if (info(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c)) < least) {
      least = info(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(c));
      drop = map[c];
    }
  }
  return drop;
}

// The free parameter with the largest 1-sigma relative to its reference above
// kMaxRelativeSigma; -1 when none.
int LeastCertainParameter(const std::array<double, kParamCount>& var, const std::vector<bool>& free,
                          const Fixed& fixed, const std::array<double, kParamCount>& values) {
  int drop = -1;
  double worst = kMaxRelativeSigma;
  for (int j = 0; j < kParamCount; ++j) {
    if (!free[j]) continue;
    const double rel = std::sqrt(var[j]) * fixed.scale[j] / Reference(fixed, j, values[j]);
    if (rel > worst) {
      worst = rel;
      drop = j;
    }
  }
  return drop;
}

// Solves on pf, then checks the free parameters on pc (every cov_stride-th sample of pf:
// J^T J of evenly thinned samples is J^T J / cov_stride, so the variances are scaled
// back); holds at its prior one the log does not excite (rank check, covariance, 1-sigma)
// and solves again, until every free parameter is identifiable.
FinalSolve SolveIdentifiable(const Prepared& pf, const Prepared& pc, const Fixed& fixed, int max_iterations,
                             std::vector<bool>* free, std::array<double, kParamCount>* warm) {
  FinalSolve f;
  for (int round = 0; round < kParamCount; ++round) {
    Problem prob(pf, fixed, *free, warm);
    f.s = prob.Run(max_iterations);
    Problem thin(pc, fixed, *free);
    thin.SetState(f.s.z, f.s.bias);
    const double thinning = static_cast<double>(thin.residual_blocks()) / static_cast<double>(prob.residual_blocks());
    // Rank check on J^T J of the free z (bias block last, always kept).
    const Eigen::MatrixXd info = thin.Information();
    const std::vector<int> map = FreeIndices(*free);
    const std::array<double, kParamCount> values = ValuesOf(fixed, f.s.z);
    std::string with;
    int drop = RankDeficientParameter(info, map, fixed, values, &with);
    std::string reason = drop < 0 ? "" : "the log does not tell it apart" + (with.empty() ? "" : " from " + with) +
                                             " (normalised Fisher information singular)";
    if (drop < 0) {
      const std::size_t per_sample = fixed.torque_unused ? 3 : 6;
      const std::size_t dof =
          std::max<std::size_t>(prob.residual_blocks() * per_sample, map.size() + 4) - map.size() - 3;
      const double s2 = 2.0 * f.s.cost / static_cast<double>(dof);
      if (!thin.Covariance(&f.var)) {
        // Rank-deficient for Ceres although not by the eigenvalue test.
        drop = LeastInformedParameter(info, map);
        reason = "the least informed of parameters whose covariance is rank-deficient";
      } else {
        f.corr_time = CorrelationTime(pf, fixed, ValuesOf(fixed, f.s.z), f.s.bias);
        for (int j = 0; j < kParamCount; ++j) f.var[j] *= s2 * f.corr_time * thinning;
        drop = LeastCertainParameter(f.var, *free, fixed, values);
        if (drop >= 0) {
          reason = "its 1-sigma is " +
                   Num(100 * std::sqrt(f.var[drop]) * fixed.scale[drop] / Reference(fixed, drop, values[drop])) +
                   " % of its magnitude (over " + Num(100 * kMaxRelativeSigma) + " %): the log hardly excites it";
        }
      }
    }
    if (drop < 0) break;
    f.reason[drop] = reason;
    (*free)[drop] = false;
    *warm = f.s.z;
    (*warm)[drop] = 0.0;  // held at its prior
  }
  return f;
}

void CheckPayloadChanges(const robot::Robot& prior, const std::vector<PayloadChange>& changes) {
  double carried = prior.body.mass_kg;
  for (const PayloadChange& change : changes) {
    carried += change.mass_kg;
    if (!std::isfinite(change.t_s) || !std::isfinite(change.mass_kg) || carried <= 0.0) {
      std::ostringstream os;
      os << "payload change at " << change.t_s << " s of " << change.mass_kg << " kg: "
         << (carried <= 0.0 ? "leaves no mass (the robot file's is " + Num(prior.body.mass_kg) + " kg)" : "not a number");
      throw std::invalid_argument(os.str());
    }
  }
}

// A parameter fitted outside the Ceres solve into the result, its sigma scaled by the
// residuals' correlation time, and into the fitted robot when identifiable.
void ReportScalar(const char* key, double prior_value, const ScalarEstimate& e, double corr_time,
                  AerialFitResult* result) {
  FitParameter p;
  p.key = key;
  p.prior = prior_value;
  p.identifiable = e.identifiable;
  p.estimate = e.value;
  p.sigma = e.identifiable ? e.sigma * std::sqrt(corr_time) : 0.0;
  if (!e.identifiable) {
    p.reason = !e.note.empty() ? e.note : "the re-solved cost's profile is flat, its 1-sigma over 30 %, or it ends at "
                                          "its search's edge";
  }
  if (e.identifiable) robot::SetParameter(result->fitted, key, e.value);
  result->parameters.push_back(p);
}

// The parameters of the Ceres solve, tau_m and the voltage exponent into the result and
// the fitted robot.
void ReportParameters(const FinalSolve& f, const Fixed& fixed, const std::vector<bool>& free,
                      const ScalarEstimate& tau, const ScalarEstimate& exponent, const robot::Robot& prior,
                      const AerialFitOptions& options, AerialFitResult* result) {
  const auto values = ValuesOf(fixed, f.s.z);
  for (int j = 0; j < kParamCount; ++j) {
    if (j == kMass && options.payload_changes.empty()) continue;  // given, not a fit result
    if ((j == kRotorDrag || j == kRotorDragMoment) && !options.fit_rotor_drag) continue;  // not modelled
    FitParameter fp;
    fp.key = kKeys[j];
    fp.prior = fixed.prior[j];
    fp.identifiable = free[j];
    fp.estimate = free[j] ? values[j] : fixed.prior[j];
    fp.sigma = free[j] ? fixed.scale[j] * std::sqrt(f.var[j]) : 0.0;
    if (!free[j]) fp.reason = f.reason[j];
    if (free[j]) robot::SetParameter(result->fitted, fp.key, fp.estimate);
    result->parameters.push_back(fp);
  }
  ReportScalar(kTimeConstantKey, prior.rotors.time_constant_s, tau, f.corr_time, result);
  if (options.fit_voltage_exponent) {
    ReportScalar(kVoltageExponentKey, prior.rotors.thrust_voltage_exponent, exponent, f.corr_time, result);
  }
}

// Measured and predicted signals (predicted = measured - residual), thinned for plots.
AerialPrediction PredictionOf(const Prepared& p, const Residuals& residuals) {
  const std::size_t stride =
      std::max<std::size_t>(1, (p.samples.size() + kMaxPredictionSamples - 1) / kMaxPredictionSamples);
  const std::size_t m = (p.samples.size() + stride - 1) / stride;
  AerialPrediction pr;
  pr.t_s.resize(m);
  pr.measured_force_mps2.resize(static_cast<Eigen::Index>(m), 3);
  pr.predicted_force_mps2.resize(static_cast<Eigen::Index>(m), 3);
  pr.measured_angular_accel_rad_s2.resize(static_cast<Eigen::Index>(m), 3);
  pr.predicted_angular_accel_rad_s2.resize(static_cast<Eigen::Index>(m), 3);
  for (std::size_t i = 0, k = 0; k < p.samples.size(); k += stride, ++i) {
    const Eigen::Index r = static_cast<Eigen::Index>(i);
    pr.t_s[i] = p.grid->a.t_s[p.index[k]];
    for (int c = 0; c < 3; ++c) {
      pr.measured_force_mps2(r, c) = p.samples[k].f[c];
      pr.predicted_force_mps2(r, c) = p.samples[k].f[c] - residuals.r[k][c];
      pr.measured_angular_accel_rad_s2(r, c) = p.samples[k].wdot[c];
      pr.predicted_angular_accel_rad_s2(r, c) = p.samples[k].wdot[c] - residuals.r[k][3 + c];
    }
  }
  return pr;
}

// Prediction errors on every in-air sample of p (at the delay found), each model with its
// own motor lag and voltage exponent and the mean accelerometer bias; the prediction of
// the fitted model.
void ReportPredictions(Prepared& p, Grid& grid, const Fixed& fixed, const std::vector<bool>& free,
                       const FinalSolve& f, const robot::Robot& prior, double exponent, AerialFitResult* result) {
  const auto values = ValuesOf(fixed, f.s.z);
  std::array<double, kParamCount> fitted_values{};
  for (int j = 0; j < kParamCount; ++j) fitted_values[j] = free[j] ? values[j] : fixed.prior[j];
  SetVoltageExponent(grid, prior.rotors.thrust_voltage_exponent);
  ApplyLag(p, prior.rotors.time_constant_s);
  result->prior_error = ErrorOf(Evaluate(p, fixed, fixed.prior, MeanForceResidual(p, fixed, fixed.prior)));
  SetVoltageExponent(grid, exponent);
  ApplyLag(p, result->fitted.rotors.time_constant_s);
  const std::array<double, 3> bias = MeanForceResidual(p, fixed, fitted_values);
  const Residuals fitted_residuals = Evaluate(p, fixed, fitted_values, bias);
  result->fitted_error = ErrorOf(fitted_residuals);
  result->prediction = PredictionOf(p, fitted_residuals);
}

// The residual weights at a first estimate: one solve from the prior on the search's
// samples, then each group's RMS there (a poor prior would otherwise weigh the groups by
// its own error); the estimate's normalised unknowns go to *first (a warm start).
Fixed WeightsAtFirstEstimate(const Prepared& p, Fixed fixed, const std::vector<bool>& free, std::size_t stride,
                             const AerialFitOptions& options, std::array<double, kParamCount>* first) {
  fixed.analytic_derivatives = options.analytic_derivatives;
  const Prepared q = Subsample(p, stride);
  Problem prob(q, fixed, free);
  const Solve s = prob.Run(options.max_iterations);
  const std::array<double, kParamCount> values = ValuesOf(fixed, s.z);
  const PredictionError e = ErrorOf(Evaluate(p, fixed, values, MeanForceResidual(p, fixed, values)));
  fixed.sigma_f = std::max(e.specific_force_mps2, 1e-6);
  fixed.sigma_w = std::max(e.angular_accel_rad_s2, 1e-6);
  *first = s.z;
  return fixed;
}

// Why the result cannot stand as a fit (empty when it can): a delay at an edge of its
// search, an implausible accelerometer bias, an impossible estimate, a fitted robot file
// that fails its checks.
// A delay at the search's edge (-1 sample or max_delay).
bool AtSearchEdge(int d, int max_delay) { return max_delay > 0 && (d == max_delay || d == -1); }

// torque_unused: the gyro's delay at its edge was taken as the torque side not identified
// (FitAerial), not as a failure.
std::string FailureOf(const AerialFitResult& r, Delays delay, int max_delay, const AerialFitOptions& o,
                      bool torque_unused) {
  std::ostringstream os;
  os.precision(4);
  const double step_ms = 1e3 / o.rate_hz;
  for (const auto& [name, d] : {std::pair<const char*, int>{"gyro", delay.gyro}, {"accelerometer", delay.accel}}) {
    if (torque_unused && d == delay.gyro && std::string(name) == "gyro") continue;
    if (AtSearchEdge(d, max_delay)) {
      os << "the " << name << " delay " << d * step_ms << " ms is at the edge of its search (" << -step_ms << " to "
         << max_delay * step_ms << " ms): the log's timing is not what the fit can model, or the flight does not "
            "excite the delay (residual correlation "
         << r.residual_correlation_samples << " samples)";
      return os.str();
    }
  }
  const double bias = std::sqrt(r.accel_bias_mps2[0] * r.accel_bias_mps2[0] + r.accel_bias_mps2[1] * r.accel_bias_mps2[1] +
                                r.accel_bias_mps2[2] * r.accel_bias_mps2[2]);
  if (bias > o.max_accel_bias_mps2) {
    os << "an accelerometer bias of " << bias << " m/s^2 (over " << o.max_accel_bias_mps2
       << "): far beyond a sensor's offset, the model misses a force (motor outputs that are not the rotors', ground "
          "contact)";
    return os.str();
  }
  auto value = [&](const std::string& key) {
    for (const FitParameter& p : r.parameters) {
      if (p.key == key) return p.estimate;
    }
    return robot::GetParameter(r.fitted, key);
  };
  struct Rule {
    const char* key;
    bool ok;
    const char* what;
  };
  auto sigma = [&](const std::string& key) {
    for (const FitParameter& p : r.parameters) {
      if (p.key == key && p.identifiable) return p.sigma;
    }
    return 0.0;
  };
  const double J[3] = {value(kKeys[kJx]), value(kKeys[kJy]), value(kKeys[kJz])};
  const double s2 = std::pow(sigma(kKeys[kJx]), 2) + std::pow(sigma(kKeys[kJy]), 2) + std::pow(sigma(kKeys[kJz]), 2);
  // A flat airframe has J_z close to J_x + J_y: an estimate is held to the inequality
  // within 3 sigma of the excess (the sum of the three variances).
  bool triangle = true;
  for (int a = 0; a < 3; ++a) triangle = triangle && J[a] - J[(a + 1) % 3] - J[(a + 2) % 3] <= 3 * std::sqrt(s2);
  const Rule rules[] = {
      {kKeys[kMaxThrust], value(kKeys[kMaxThrust]) > 0, "is not positive"},
      {kKeys[kQuadratic], value(kKeys[kQuadratic]) >= 0 && value(kKeys[kQuadratic]) <= 1, "is outside [0, 1]"},
      {kKeys[kDragTorque], value(kKeys[kDragTorque]) >= 0, "is negative"},
      {kKeys[kDrag], value(kKeys[kDrag]) >= 0, "is negative"},
      {kKeys[kRotorDrag], value(kKeys[kRotorDrag]) >= 0, "is negative"},
      {kKeys[kRotorDragMoment], value(kKeys[kRotorDragMoment]) >= 0, "is negative"},
      {"body.inertia_kg_m2", J[0] > 0 && J[1] > 0 && J[2] > 0, "has a principal moment <= 0"},
      {"body.inertia_kg_m2", triangle, "breaks the triangle inequality (a moment above the sum of the other two)"},
      {kKeys[kMass], value(kKeys[kMass]) > 0, "is not positive"},
  };
  for (const Rule& rule : rules) {
    if (!rule.ok) return std::string("the estimate of ") + rule.key + " " + rule.what + ": no robot has it";
  }
  try {
    robot::Validate(r.fitted, "the fitted robot file");
  } catch (const robot::RobotFileError& e) {
    return e.what();
  }
  return "";
}

std::string FitSummary(const Grid& grid, const Prepared& p, std::size_t solved_samples, const FinalSolve& f,
                       const AerialFitResult& result, const std::string& exponent_note) {
  std::ostringstream os;
  os << grid.airframe.name << " fit on " << solved_samples << " of " << p.samples.size() << " in-air samples ("
     << p.air_time_s << " s), gyro delay " << result.gyro_delay_s * 1e3 << " ms, accelerometer delay "
     << result.accel_delay_s * 1e3 << " ms, residual correlation " << f.corr_time << " samples: " << f.s.report
     << (grid.airframe.tilting() && !grid.has_servo ? "; no servo angles in the log, tilt taken as 0" : "")
     << (grid.has_velocity ? "" : "; no velocity, drag held at its prior")
     << (grid.has_voltage ? "" : "; no battery voltage, nominal voltage used");
  for (const auto& note : grid.notes) os << "; " << note;
  if (!exponent_note.empty()) os << "; " << exponent_note;
  os << "; phases: " << grid.phases.Summary();
  return os.str();
}

// The parameters held before any solve, and why: the drag terms without a velocity, the
// rotor drag unless asked for, the mass without a payload change (else it is F_max's scale).
std::array<std::string, kParamCount> InitialHolds(const Grid& grid, const AerialFitOptions& options,
                                                  std::vector<bool>* free) {
  std::array<std::string, kParamCount> held{};
  if (!grid.has_velocity) {
    for (int j : {kDrag, kRotorDrag, kRotorDragMoment}) {
      (*free)[j] = false;
      held[j] = "the log has no velocity (or no attitude), which the drag acts on";
    }
  }
  if (!options.fit_rotor_drag) (*free)[kRotorDrag] = (*free)[kRotorDragMoment] = false;
  if (options.payload_changes.empty()) (*free)[kMass] = false;
  return held;
}

// The gyro's delay is found from the angular acceleration alone: at an edge of its search
// the rotors' torque does not explain it (a flight that hardly turns, or torques the model
// lacks: contact, the servos' reaction), and nothing on the torque side can be identified
// from it. Then the torque side is held (with the reason, returned) and the force side is
// fitted alone; else returns "".
std::string HoldTorqueSideAtGyroEdge(Delays delay, int max_delay, const AerialFitOptions& options, Fixed* fixed,
                                     std::vector<bool>* free, std::array<std::string, kParamCount>* held) {
  if (!AtSearchEdge(delay.gyro, max_delay)) return "";
  fixed->torque_unused = true;
  fixed->sigma_w = 1e12;
  std::ostringstream os;
  os << "the gyro delay ends at the edge of its search (" << delay.gyro * 1e3 / options.rate_hz << " ms of -"
     << 1e3 / options.rate_hz << " to " << max_delay * 1e3 / options.rate_hz
     << " ms): the rotors' torque does not explain the angular acceleration, so the torque side is not identified "
        "from this log";
  for (int j : {kDragTorque, kJx, kJy, kJz, kHeight, kComX, kRotorDragMoment}) {
    if ((*free)[j]) (*held)[j] = os.str();
    (*free)[j] = false;
  }
  return os.str();
}

}  // namespace

PredictionError EvaluateAerial(const LogSeries& log, const robot::Robot& model, const AerialFitOptions& options) {
  const Grid g = AlignForFit(log, model, options);
  Prepared p = Prepare(g, options, Delays{});
  ApplyLag(p, model.rotors.time_constant_s);
  Fixed fixed = MakeFixed(p, model);
  return ErrorOf(Evaluate(p, fixed, fixed.prior, MeanForceResidual(p, fixed, fixed.prior)));
}

AerialFitResult FitAerial(const LogSeries& log, const robot::Robot& prior, const AerialFitOptions& options) {
  CheckPayloadChanges(prior, options.payload_changes);
  AerialFitResult result;
  result.fitted = prior;
  Grid grid = AlignForFit(log, prior, options);
  result.model = grid.airframe.name;
  result.phases = grid.phases;
  result.phase_t_s = grid.a.t_s;
  Prepared p = Prepare(grid, options, Delays{});
  result.air_time_s = p.air_time_s;
  if (p.air_time_s < 1.0) {
    result.status = FitStatus::kNotEnoughData;
    std::ostringstream os;
    os << log.source << ": " << p.air_time_s << " s of free flight usable (" << grid.phases.Summary()
       << "); the fit needs at least 1 s";
    result.summary = os.str();
    return result;
  }
  std::vector<bool> free(kParamCount, true);
  std::array<std::string, kParamCount> held = InitialHolds(grid, options, &free);

  // The searches solve on every search_stride-th sample (about max_search_samples of
  // them), the final fit on at most about max_final_samples (beyond that, longer logs
  // add little: neighbouring residuals are correlated through the gyro derivative).
  const std::size_t search_stride =
      std::max<std::size_t>(4, p.samples.size() / std::max<std::size_t>(1, options.max_search_samples));
  const std::size_t final_stride =
      std::max<std::size_t>(1, p.samples.size() / std::max<std::size_t>(1, options.max_final_samples));
  // One normalisation for every candidate: the residual RMS at a first estimate.
  ApplyLag(p, prior.rotors.time_constant_s);
  std::array<double, kParamCount> first{};
  const Fixed fixed = WeightsAtFirstEstimate(p, MakeFixed(p, prior), free, search_stride, options, &first);
  LagSearch search(grid, options, fixed, free, search_stride);
  search.warm() = first;
  Delays delay;
  double tau_s = prior.rotors.time_constant_s;
  search.FindDelaysAndLag(&delay, &tau_s);
  if (delay.gyro != 0 || delay.accel != 0) p = Prepare(grid, options, delay);
  ScalarEstimate exponent = search.FitVoltageExponent(p, tau_s, prior.rotors.thrust_voltage_exponent);
  if (exponent.identifiable) {
    // The delays again under the fitted voltage factor (at the prior's exponent the thrust
    // drifts over the discharge, and the accelerometer delay follows the drift), and the
    // exponent again at the delays they moved to.
    const Delays before = delay;
    search.FindDelaysAndLag(&delay, &tau_s);
    if (delay.gyro != before.gyro || delay.accel != before.accel) {
      p = Prepare(grid, options, delay);
      exponent = search.FitVoltageExponent(p, tau_s, prior.rotors.thrust_voltage_exponent);
    }
  }
  const ScalarEstimate tau = search.ProfileLag(p, tau_s, prior.rotors.time_constant_s);

  // The rotor speeds of the final solve at the search's estimate of k.
  if (free[kQuadratic]) grid.rotor_speed_quadratic = ValuesOf(fixed, search.warm())[kQuadratic];
  const int max_delay = static_cast<int>(std::floor(options.max_sensor_delay_s * options.rate_hz + 1e-9));
  Fixed final_fixed = fixed;
  const std::string torque_note = HoldTorqueSideAtGyroEdge(delay, max_delay, options, &final_fixed, &free, &held);
  Prepared pf = Subsample(p, final_stride);
  ApplyLag(pf, tau.value);
  Prepared pc = Subsample(pf, std::max<std::size_t>(1, pf.samples.size() / std::max<std::size_t>(1, options.max_covariance_samples)));
  FinalSolve f = SolveIdentifiable(pf, pc, final_fixed, options.max_iterations, &free, &search.warm());
  for (int j = 0; j < kParamCount; ++j) {
    if (!held[j].empty()) f.reason[j] = held[j];
  }

  ReportParameters(f, final_fixed, free, tau, exponent, prior, options, &result);
  result.accel_bias_mps2 = {f.s.bias[0], f.s.bias[1], f.s.bias[2]};
  result.gyro_delay_s = delay.gyro / options.rate_hz;
  result.accel_delay_s = delay.accel / options.rate_hz;
  result.residual_correlation_samples = f.corr_time;
  ReportPredictions(p, grid, fixed, free, f, prior, exponent.value, &result);
  result.status = f.s.converged ? FitStatus::kConverged : FitStatus::kNotConverged;
  result.failure = FailureOf(result, delay, max_delay, options, final_fixed.torque_unused);
  if (!result.failure.empty()) result.status = FitStatus::kFailed;
  result.summary = (result.failure.empty() ? "" : "failed: " + result.failure + "; ") +
                   (torque_note.empty() ? "" : torque_note + "; ") +
                   FitSummary(grid, p, pf.samples.size(), f, result, exponent.note);
  return result;
}

}  // namespace capsule::sysid
