#include "capsule/sysid/excitation.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "capsule/dynamics/mixer.h"
#include "capsule/sysid/multirotor.h"

namespace capsule::sysid {
namespace {

using formats::Mode;
using formats::Setpoint;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kRateHz = 50;        // the setpoint stream (capsule refine's default)
constexpr double kFadeS = 2.0;        // the sweeps' fade in and out
constexpr double kLimitShare = 0.85;  // of every limit the sweeps may use
constexpr double kWheelHoldS = 2.0;   // each speed level of the wheel steps
constexpr double kWheelAccelMps2 = 0.5;
constexpr double kRestS = 1.0;        // at rest after the landing
constexpr double kMinWheelStepMps = 0.1;
constexpr double kDerivativeStepS = 1e-3;
constexpr int kChannelCount = 4;      // x, y, z, yaw
// The band's top over the attitude loop's bandwidth: the 5-point derivative the fit
// takes of the gyro underestimates a harmonic's angular acceleration by about
// 0.57 (2 pi f dt)^2, which biases the inertia up (at 400 Hz: 0.074 % at 2.3 Hz, twice
// the bandwidth of CapsuleBot's roll loop; 0.026 % at 1.35 Hz).
constexpr double kBandTop = 1.25;

double Round(double t) { return std::ceil(t * kRateHz - 1e-9) / kRateHz; }  // up to the setpoint grid

// Quintic ramp 10 s^3 - 15 s^4 + 6 s^5 over [0, T] and its first two derivatives.
void Ramp(double t, double T, double* w, double* dw, double* ddw) {
  if (t <= 0 || t >= T) {
    *w = t >= T ? 1 : 0, *dw = 0, *ddw = 0;
    return;
  }
  const double s = t / T;
  *w = s * s * s * (10 - 15 * s + 6 * s * s);
  *dw = 30 * s * s * (1 - s) * (1 - s) / T;
  *ddw = 60 * s * (1 - s) * (1 - 2 * s) / (T * T);
}

// The fade of a sweep of length D: rises over [0, kFadeS], falls over [D - kFadeS, D].
void Fade(double t, double D, double* w, double* dw, double* ddw) {
  double a, da, dda, b, db, ddb;
  Ramp(t, kFadeS, &a, &da, &dda);
  Ramp(D - t, kFadeS, &b, &db, &ddb);
  db = -db;  // d/dt of b(D - t)
  *w = a * b, *dw = da * b + a * db, *ddw = dda * b + 2 * da * db + a * ddb;
}

// One channel's multi-sine: sum_k c_k sin(w_k (t - shift) + phi_k) with its derivatives.
// `integrated`: the channel is an acceleration, the value returned its double integral
// (c_k = -A / w_k^2), so the second derivative is the sum of A sin.
struct Multisine {
  std::vector<double> omega_rad_s, phase_rad;
  double amplitude = 0;  // A
  bool integrated = true;
  double shift_s = 0;

  void Eval(double t, double* f, double* df, double* ddf) const {
    *f = *df = *ddf = 0;
    for (size_t k = 0; k < omega_rad_s.size(); ++k) {
      const double w = omega_rad_s[k], x = w * (t - shift_s) + phase_rad[k];
      const double c = integrated ? -amplitude / (w * w) : amplitude;
      *f += c * std::sin(x), *df += c * w * std::cos(x), *ddf -= c * w * w * std::sin(x);
    }
  }
};

// The sweep of one channel, faded: g = w(t) m(t) and its derivatives.
void Faded(const Multisine& m, double t, double D, double* g, double* dg, double* ddg) {
  double w, dw, ddw, f, df, ddf;
  Fade(t, D, &w, &dw, &ddw);
  m.Eval(t, &f, &df, &ddf);
  *g = w * f, *dg = dw * f + w * df, *ddg = ddw * f + 2 * dw * df + w * ddf;
}

// The flat outputs at sweep time t: COM position, velocity, acceleration (W), yaw.
struct FlatPoint {
  Vector3d p = Vector3d::Zero(), v = Vector3d::Zero(), a = Vector3d::Zero();
  double yaw = 0, yaw_rate = 0;
};

struct Sweep {
  Multisine channel[kChannelCount];
  bool used[kChannelCount] = {false, false, false, false};
  Vector3d hover = Vector3d::Zero();
  double duration_s = 0;

  FlatPoint At(double t) const {
    FlatPoint out;
    out.p = hover;
    for (int c = 0; c < kChannelCount; ++c) {
      if (!used[c]) continue;
      double g, dg, ddg;
      Faded(channel[c], t, duration_s, &g, &dg, &ddg);
      if (c < 3) {
        out.p[c] += g, out.v[c] = dg, out.a[c] = ddg;
      } else {
        out.yaw = g, out.yaw_rate = dg;
      }
    }
    return out;
  }
};

// R_WB whose z axis is the thrust vector's, with the heading of `yaw` (the onboard
// controller's construction, aerial_controller.cc), and the collective thrust.
Matrix3d AttitudeOf(const robot::Robot& robot, const FlatPoint& f, double* thrust_n) {
  const Vector3d force =
      robot.body.mass_kg * (f.a + Vector3d(0, 0, robot::kGravity)) + robot.body.linear_drag_n_s_m * f.v;
  *thrust_n = force.norm();
  const Vector3d z = force.normalized();
  const Vector3d x_c(std::cos(f.yaw), std::sin(f.yaw), 0);
  const Vector3d y = z.cross(x_c).normalized();
  const Vector3d x = y.cross(z);
  Matrix3d R;
  R << x, y, z;
  return R;
}

Vector3d Vee(const Matrix3d& S) { return Vector3d(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) / 2; }

Eigen::Vector4d QuaternionOf(const Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
}

Matrix3d RotationOf(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

// r_AB_B: the COM from the robot centre (dynamics/centre.h).
Vector3d ComFromCentre_B(const robot::Robot& robot) {
  return Vector3d(robot.geometry.com_offset_x_m, 0, -robot.geometry.rotor_height_m);
}

// The air setpoint of the sweep at its time t (trajectory time t0 + t).
Setpoint SweepSetpoint(const robot::Robot& robot, const Sweep& sweep, double t, double t0) {
  const FlatPoint f = sweep.At(t);
  double thrust = 0, unused = 0;
  const Matrix3d R = AttitudeOf(robot, f, &thrust);
  const Matrix3d Rp = AttitudeOf(robot, sweep.At(t + kDerivativeStepS), &unused);
  const Matrix3d Rm = AttitudeOf(robot, sweep.At(t - kDerivativeStepS), &unused);
  Setpoint sp;
  sp.t_s = t0 + t;
  sp.mode = Mode::kAir;
  sp.p_WA = f.p - R * ComFromCentre_B(robot);
  sp.v_W = f.v;
  sp.yaw_rad = f.yaw;
  sp.q_WB = QuaternionOf(R);
  sp.thrust_n = thrust;
  sp.w_WB_B = Vee(R.transpose() * (Rp - Rm) / (2 * kDerivativeStepS));
  return sp;
}

// A level flight setpoint of the take-off or landing: the COM at p_WB moving at v_W.
Setpoint LevelSetpoint(const robot::Robot& robot, Mode mode, double t, const Vector3d& p_WB, const Vector3d& v_W,
                       double a_z) {
  Setpoint sp;
  sp.t_s = t;
  sp.mode = mode;
  sp.p_WA = p_WB - ComFromCentre_B(robot);
  sp.v_W = v_W;
  sp.thrust_n = robot.body.mass_kg * (robot::kGravity + a_z);
  return sp;
}

Setpoint WheelSetpoint(double t, Mode mode, const Vector3d& p_WA, double speed, const robot::Robot& robot) {
  Setpoint sp;
  sp.t_s = t;
  sp.mode = mode;
  sp.p_WA = p_WA;
  sp.v_W = Vector3d(speed, 0, 0);
  sp.forward_speed_mps = speed;
  if (mode == Mode::kTransition) sp.thrust_n = robot.body.mass_kg * robot::kGravity;
  return sp;
}

// The wheel steps: speed levels 0, +v, 0, -v, 0, +v/2, -v/2, 0, each held kWheelHoldS,
// changed at kWheelAccelMps2; the net travel is zero. Returns (speed, travel) at t.
struct WheelSteps {
  double v = 0;
  std::vector<double> levels;
  double Duration() const { return levels.empty() ? 0 : levels.size() * kWheelHoldS; }
  // Speed at t: each level's segment starts with a ramp from the previous level.
  double Speed(double t) const {
    if (levels.empty() || t <= 0) return 0;
    const size_t i = std::min(levels.size() - 1, static_cast<size_t>(t / kWheelHoldS));
    const double from = i == 0 ? 0 : levels[i - 1], to = levels[i];
    const double ramp = std::abs(to - from) / kWheelAccelMps2;
    const double local = t - i * kWheelHoldS;
    if (local >= ramp || ramp == 0) return to;
    return from + (to - from) * local / ramp;
  }
};

std::vector<double> WheelLevels(double v) { return {0, v, 0, -v, 0, v / 2, -v / 2, 0}; }

// The largest excursion of the wheel steps at speed 1 m/s (they scale with v^2 / v).
double WheelExcursion(const WheelSteps& steps) {
  double x = 0, peak = 0;
  const double dt = 1 / (10 * kRateHz);
  for (double t = 0; t < steps.Duration(); t += dt) {
    x += steps.Speed(t) * dt;
    peak = std::max(peak, std::abs(x));
  }
  return peak;
}

struct Part {
  const char* name;
  const char* excites;
  std::vector<std::string> parameters;
};

// Which parameters each part of the flight is there for (ExcitingPart).
const std::vector<Part>& Parts() {
  static const std::vector<Part> parts = {
      {"x", "the pitch sweep (acceleration along x_W)",
       {"body.inertia_kg_m2[1]", "geometry.rotor_height_m", "geometry.com_offset_x_m", "body.linear_drag_n_s_m",
        "rotors.rotor_drag_n_s_m", "rotors.rotor_drag_moment_n_s"}},
      {"y", "the roll sweep (acceleration along y_W)",
       {"body.inertia_kg_m2[0]", "body.linear_drag_n_s_m", "rotors.rotor_drag_n_s_m", "rotors.rotor_drag_moment_n_s"}},
      {"z", "the thrust sweep (vertical acceleration)",
       {"rotors.max_thrust_n", "rotors.thrust_curve_quadratic", "rotors.time_constant_s"}},
      {"yaw", "the yaw sweep (yaw angle)", {"body.inertia_kg_m2[2]", "rotors.drag_torque_coeff_m"}},
      {"wheel", "the wheel speed steps", {"wheels.rolling_resistance", "geometry.rotor_height_m"}},
  };
  return parts;
}

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string Fixed(double v, int digits) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

struct LimitTracker {
  std::vector<ExcitationLimit> limits;
  void Add(const std::string& name, double value, double limit, double t) {
    for (ExcitationLimit& l : limits) {
      if (l.name != name) continue;
      if (value > l.value) l.value = value, l.t_s = t;
      return;
    }
    limits.push_back({name, value, limit, t});
  }
};

// Rotor thrusts of a multirotor for the wrench (F along z_B, tau_B): least squares on
// the layout's allocation matrix.
Eigen::VectorXd MultirotorThrusts(const robot::Robot& robot, const Airframe& airframe, double force_n,
                                  const Vector3d& torque) {
  const int n = static_cast<int>(airframe.rotors.size());
  Eigen::MatrixXd A(4, n);
  const Eigen::VectorXd tilt = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd unit = Eigen::VectorXd::Zero(n);
    unit[i] = 1;
    Vector3d f, tau;
    MultirotorWrench_B(airframe, unit, tilt, robot.geometry.com_offset_x_m, robot.geometry.rotor_height_m,
                       robot.rotors.drag_torque_coeff_m, &f, &tau);
    A(0, i) = f[2];
    A.block<3, 1>(1, i) = tau;
  }
  Eigen::Vector4d b(force_n, torque[0], torque[1], torque[2]);
  return A.completeOrthogonalDecomposition().solve(b);
}

}  // namespace

ExcitationBox ParseExcitationBox(const std::string& text) {
  ExcitationBox box;
  std::stringstream items(text);
  std::string item;
  int axis = 0;
  const char* names[3] = {"X", "Y", "Z"};
  while (std::getline(items, item, ',')) {
    if (axis >= 3) throw ExcitationError("--box '" + text + "': more than three ranges (X0:X1,Y0:Y1,Z0:Z1)");
    const size_t colon = item.find(':');
    double lo = 0, hi = 0;
    bool ok = colon != std::string::npos;
    if (ok) {
      try {
        size_t used_lo = 0, used_hi = 0;
        const std::string a = item.substr(0, colon), b = item.substr(colon + 1);
        lo = std::stod(a, &used_lo), hi = std::stod(b, &used_hi);
        ok = used_lo == a.size() && used_hi == b.size() && std::isfinite(lo) && std::isfinite(hi);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok) throw ExcitationError("--box '" + text + "': " + names[axis] + " range '" + item + "' is not LO:HI in metres");
    if (!(hi > lo)) throw ExcitationError("--box '" + text + "': " + names[axis] + " range '" + item + "' is empty (LO >= HI)");
    box.lo[axis] = lo, box.hi[axis] = hi;
    ++axis;
  }
  if (axis != 3) throw ExcitationError("--box '" + text + "': expected three ranges X0:X1,Y0:Y1,Z0:Z1");
  return box;
}

const std::vector<std::string>& ExcitedParameterNames() {
  static const std::vector<std::string> names = {
      "rotors.max_thrust_n",      "rotors.thrust_curve_quadratic", "rotors.drag_torque_coeff_m",
      "body.inertia_kg_m2[0]",    "body.inertia_kg_m2[1]",         "body.inertia_kg_m2[2]",
      "geometry.rotor_height_m",  "geometry.com_offset_x_m",       "body.linear_drag_n_s_m",
      "rotors.time_constant_s",   "rotors.rotor_drag_n_s_m",       "rotors.rotor_drag_moment_n_s",
      "wheels.rolling_resistance"};
  return names;
}

std::string ExcitingPart(const std::string& parameter) {
  std::string out;
  for (const Part& p : Parts()) {
    if (!Contains(p.parameters, parameter)) continue;
    out += (out.empty() ? "" : " and ") + std::string(p.excites);
  }
  return out.empty() ? out : out + " of capsule excite's flight";
}

std::vector<ExcitationLimit> ExcitationLimitsOf(const robot::Robot& robot, const formats::Trajectory& trajectory,
                                                const ExcitationBox& box) {
  const double deg = M_PI / 180;
  const Airframe airframe = AirframeOf(robot);
  const bool bicopter = robot.airframe.model == robot::AirframeModel::kBicopter;
  const dynamics::MixerGeometry mixer = dynamics::MixerGeometryFromRobot(robot);
  const Vector3d J(robot.body.inertia_kg_m2[0], robot.body.inertia_kg_m2[1], robot.body.inertia_kg_m2[2]);
  const double room = 0.5 * *std::max_element(robot.geometry.size_m.begin(), robot.geometry.size_m.end()) +
                      robot.maps.clearance_margin_m;
  LimitTracker out;
  const std::vector<Setpoint>& sps = trajectory.setpoints;
  std::vector<Eigen::Vector2d> tilt(sps.size(), Eigen::Vector2d::Zero());
  for (size_t k = 0; k < sps.size(); ++k) {
    const Setpoint& sp = sps[k];
    if (!formats::IsFlight(sp.mode)) continue;
    const Matrix3d R = RotationOf(sp.q_WB);
    const Vector3d p_WB = sp.p_WA + R * ComFromCentre_B(robot);
    double outside = 0;
    for (int i = 0; i < 3; ++i) {
      const double lo = box.lo[i] + (i == 2 ? 0.0 : room), hi = box.hi[i] - room;
      outside = std::max({outside, lo - p_WB[i], p_WB[i] - hi});
    }
    out.Add("outside_box_m", std::max(0.0, outside), 0, sp.t_s);
    out.Add("tilt_rad", std::acos(std::clamp(R(2, 2), -1.0, 1.0)), robot.control.aerial.max_tilt_deg * deg, sp.t_s);
    out.Add("body_rate_rad_s", sp.w_WB_B.norm(), robot.control.aerial.max_rate_rad_s, sp.t_s);
    // The torque of the body's motion: J dw/dt + w x J w, dw/dt by central differences.
    const size_t a = k > 0 && formats::IsFlight(sps[k - 1].mode) ? k - 1 : k;
    const size_t b = k + 1 < sps.size() && formats::IsFlight(sps[k + 1].mode) ? k + 1 : k;
    const Vector3d dw = b > a ? Vector3d((sps[b].w_WB_B - sps[a].w_WB_B) / (sps[b].t_s - sps[a].t_s)) : Vector3d::Zero();
    const Vector3d w = sp.w_WB_B;
    const Vector3d torque = J.cwiseProduct(dw) + w.cross(J.cwiseProduct(w));
    double lowest = 0, highest = 0;
    if (bicopter) {
      const dynamics::ActuatorSetpoint act = dynamics::MixerInverse(mixer, {sp.thrust_n, torque});
      tilt[k] = act.tilt_rad;
      lowest = act.thrust_n.minCoeff(), highest = act.thrust_n.maxCoeff();
      out.Add("servo_tilt_rad", act.tilt_rad.cwiseAbs().maxCoeff(), robot.servos.tilt_limit_deg * deg, sp.t_s);
    } else {
      const Eigen::VectorXd f = MultirotorThrusts(robot, airframe, sp.thrust_n, torque);
      lowest = f.minCoeff(), highest = f.maxCoeff();
    }
    out.Add("rotor_thrust_n", highest, robot.rotors.max_thrust_n, sp.t_s);
    out.Add("rotor_thrust_below_min_n", std::max(0.0, robot.rotors.min_thrust_n - lowest), 0, sp.t_s);
  }
  if (bicopter) {
    // The servos: rate, and the rate against the torque-speed line at the torque they
    // must give (the spinning rotor's gyroscopic torque and the tilt's acceleration).
    for (size_t k = 1; k + 1 < sps.size(); ++k) {
      if (!formats::IsFlight(sps[k - 1].mode) || !formats::IsFlight(sps[k + 1].mode)) continue;
      const double dt = (sps[k + 1].t_s - sps[k - 1].t_s) / 2;
      const Vector3d w = sps[k].w_WB_B;
      for (int i = 0; i < 2; ++i) {
        const double rate = (tilt[k + 1][i] - tilt[k - 1][i]) / (2 * dt);
        const double accel = (tilt[k + 1][i] - 2 * tilt[k][i] + tilt[k - 1][i]) / (dt * dt);
        const double th = tilt[k][i];
        const double omega = robot.rotors.max_speed_rad_s *
                             std::sqrt(std::max(0.0, sps[k].thrust_n / 2) / robot.rotors.max_thrust_n);
        const double gyro = robot.rotors.spin_inertia_kg_m2 * omega * std::abs(w[2] * std::sin(th) - w[0] * std::cos(th));
        const double torque = gyro + robot.wheels.inertia_kg_m2 * std::abs(accel);
        out.Add("servo_rate_rad_s", std::abs(rate), robot.servos.rate_limit_deg_s * deg, sps[k].t_s);
        const double line = robot.servos.speed_limit_rad_s * (1 - torque / robot.servos.torque_limit_n_m);
        // The share of the torque-speed line used: |rate| / speed available at that torque.
        out.Add("servo_torque_speed_share", line > 0 ? std::abs(rate) / line : 1e9, 1.0, sps[k].t_s);
      }
    }
  }
  return out.limits;
}

namespace {

// Everything of a design but the trajectory, from which the trajectory is built.
struct Plan {
  Sweep sweep;
  WheelSteps wheel;
  Vector3d ground_A = Vector3d::Zero();  // where the robot stands (centre A)
  double takeoff_s = 0, landing_s = 0;
};

void AddSegment(formats::Trajectory* tf, Mode mode, double start, double hold, double duration) {
  formats::TrajectorySegment seg;
  seg.index = static_cast<int>(tf->segments.size());
  seg.mode = mode;
  seg.t0_s = start + hold;
  seg.hold_s = hold;
  seg.duration_s = duration;
  seg.solver.status = "designed";
  tf->segments.push_back(seg);
  if (hold > 0) tf->mode_switches.push_back({start, Mode::kTransition});
  tf->mode_switches.push_back({start + hold, mode});
}

formats::Trajectory BuildTrajectory(const robot::Robot& robot, const Plan& plan, const ExcitationOptions& options) {
  formats::Trajectory tf;
  tf.robot = robot.name;
  tf.map = options.map;
  tf.status = "designed";
  tf.rate_hz = kRateHz;
  const double dt = 1 / kRateHz;
  const double wheel_s = Round(std::max(kRestS, plan.wheel.Duration()));
  const double hold_s = Round(robot.planning.takeoff_align_s + robot.planning.takeoff_spinup_s);
  const double takeoff_s = plan.takeoff_s, sweep_s = Round(plan.sweep.duration_s), landing_s = plan.landing_s;
  const double t_takeoff = wheel_s + hold_s, t_air = t_takeoff + takeoff_s, t_land = t_air + sweep_s;
  const double t_rest = t_land + landing_s, t_end = t_rest + kRestS;
  AddSegment(&tf, Mode::kWheel, 0, 0, wheel_s);
  AddSegment(&tf, Mode::kTakeoff, wheel_s, hold_s, takeoff_s);
  AddSegment(&tf, Mode::kAir, t_air, 0, sweep_s);
  AddSegment(&tf, Mode::kLanding, t_land, 0, landing_s);
  AddSegment(&tf, Mode::kWheel, t_rest, 0, kRestS);
  tf.duration_s = t_end;
  const Vector3d com_ground = plan.ground_A + ComFromCentre_B(robot);
  const double rise = plan.sweep.hover[2] - com_ground[2];
  double x = 0;  // the wheel steps' travel
  const long count = std::lround(t_end * kRateHz);
  for (long k = 0; k < count; ++k) {
    const double t = k * dt;
    if (t < wheel_s - 1e-9) {
      const double v = plan.wheel.Speed(t);
      tf.setpoints.push_back(WheelSetpoint(t, Mode::kWheel, plan.ground_A + Vector3d(x, 0, 0), v, robot));
      x += 0.5 * (v + plan.wheel.Speed(t + dt)) * dt;
    } else if (t < t_takeoff - 1e-9) {
      tf.setpoints.push_back(WheelSetpoint(t, Mode::kTransition, plan.ground_A, 0, robot));
    } else if (t < t_air - 1e-9) {
      // Cosine rise: z = rise (1 - cos(pi s)) / 2, s = (t - t_takeoff) / takeoff_s.
      const double s = (t - t_takeoff) / takeoff_s, w = M_PI / takeoff_s;
      const double z = rise * (1 - std::cos(M_PI * s)) / 2, vz = rise * w * std::sin(M_PI * s) / 2;
      const double az = rise * w * w * std::cos(M_PI * s) / 2;
      tf.setpoints.push_back(LevelSetpoint(robot, Mode::kTakeoff, t, com_ground + Vector3d(0, 0, z), Vector3d(0, 0, vz), az));
    } else if (t < t_land - 1e-9) {
      tf.setpoints.push_back(SweepSetpoint(robot, plan.sweep, t - t_air, t_air));
    } else if (t < t_rest - 1e-9) {
      const double v = robot.control.mode.landing_descent_mps;
      const double z = std::max(0.0, rise - v * (t - t_land));
      tf.setpoints.push_back(LevelSetpoint(robot, Mode::kLanding, t, com_ground + Vector3d(0, 0, z), Vector3d(0, 0, -v), 0));
    } else {
      tf.setpoints.push_back(WheelSetpoint(t, Mode::kWheel, plan.ground_A, 0, robot));
    }
  }
  formats::LabelSetpointSegments(&tf);
  return tf;
}

// The worst share of its limit any quantity uses (the box: 1 + the distance outside).
double WorstShare(const std::vector<ExcitationLimit>& limits) {
  double worst = 0;
  for (const ExcitationLimit& l : limits) {
    worst = std::max(worst, l.limit > 0 ? l.value / l.limit : (l.value > 0 ? 1e9 : 0.0));
  }
  return worst;
}

// The limit that uses the largest share of itself.
std::string WorstLimit(const std::vector<ExcitationLimit>& limits) {
  std::string name;
  double worst = -1;
  for (const ExcitationLimit& l : limits) {
    const double share = l.limit > 0 ? l.value / l.limit : (l.value > 0 ? 1e9 : 0.0);
    if (share > worst) worst = share, name = l.name;
  }
  return name;
}

// The channels (bits 0 x, 1 y, 2 z, 3 yaw) that drive a limited quantity: the ones a
// limit's excess shrinks.
unsigned ChannelsOf(const std::string& limit) {
  if (limit == "outside_box_m") return 0b0111;
  if (limit == "tilt_rad") return 0b0011;
  if (limit == "body_rate_rad_s") return 0b1011;
  if (limit.rfind("servo_", 0) == 0) return 0b1001;  // pitch (common tilt) and yaw (differential)
  if (limit.rfind("rotor_thrust", 0) == 0) return 0b0110;  // thrust and roll (differential thrust)
  return 0b1111;
}

// Largest |value| and |second derivative| of a faded channel over the sweep.
void Peaks(const Multisine& m, double D, double* peak, double* peak_dd) {
  *peak = *peak_dd = 0;
  for (double t = 0; t <= D; t += 1 / (4 * kRateHz)) {
    double g, dg, ddg;
    Faded(m, t, D, &g, &dg, &ddg);
    *peak = std::max(*peak, std::abs(g)), *peak_dd = std::max(*peak_dd, std::abs(ddg));
  }
}

// Builds the trajectory of `plan` and shrinks the amplitudes of the channels in `mask`
// (by 0.9: those that drive the worst limit; `together`: all of them by 0.95) until
// every setpoint is within kLimitShare of every limit.
void ShrinkToLimits(const robot::Robot& robot, const ExcitationOptions& options, Plan* plan, unsigned mask,
                    bool together, ExcitationDesign* design) {
  constexpr int kShrinkSteps = 80;
  for (int i = 0; i <= kShrinkSteps; ++i) {
    design->trajectory = BuildTrajectory(robot, *plan, options);
    design->limits = ExcitationLimitsOf(robot, design->trajectory, options.box);
    const double worst = WorstShare(design->limits);
    if (worst <= kLimitShare) return;
    if (i == kShrinkSteps) {
      throw ExcitationError("the robot's limits leave no excitation: after " + std::to_string(kShrinkSteps) +
                            " reductions of the amplitudes a setpoint still uses " + Fixed(worst * 100, 0) + " % of " +
                            WorstLimit(design->limits));
    }
    const unsigned shrink = together ? mask : mask & ChannelsOf(WorstLimit(design->limits));
    for (int c = 0; c < kChannelCount; ++c) {
      if (shrink & (1u << c)) plan->sweep.channel[c].amplitude *= together ? 0.95 : 0.9;
    }
    if (shrink == 0) {
      throw ExcitationError("the robot's limits leave no excitation: " + WorstLimit(design->limits) +
                            " is over its limit without the sweeps");
    }
  }
}


constexpr double kMinSweepRoomM = 0.25;  // each side of the hover point

void CheckParameterNames(const std::vector<std::string>& names) {
  for (const std::string& name : names) {
    if (Contains(ExcitedParameterNames(), name)) continue;
    std::string known;
    for (const std::string& n : ExcitedParameterNames()) known += (known.empty() ? "" : ", ") + n;
    throw ExcitationError("unknown parameter '" + name + "' (the fits estimate: " + known + ")");
  }
}

// The robot's half size and clearance on every side.
double RoomOf(const robot::Robot& robot) {
  return 0.5 * *std::max_element(robot.geometry.size_m.begin(), robot.geometry.size_m.end()) +
         robot.maps.clearance_margin_m;
}

// Where the flight stands and hovers in the box, and the take-off's and landing's
// lengths; returns the room each side of the hover point. Throws for a box too small.
Vector3d PlaceFlight(const robot::Robot& robot, const ExcitationBox& box, Plan* plan) {
  const double half_size = 0.5 * *std::max_element(robot.geometry.size_m.begin(), robot.geometry.size_m.end());
  const double room = RoomOf(robot);
  const char* axes[3] = {"x", "y", "z"};
  const Vector3d span = box.hi - box.lo;
  for (int i = 0; i < 2; ++i) {
    const double need = 2 * (room + kMinSweepRoomM);
    if (span[i] < need) {
      throw ExcitationError("--box too small: " + std::string(axes[i]) + " span " + Fixed(span[i], 2) +
                            " m, the flight needs at least " + Fixed(need, 2) + " m (the robot's " +
                            Fixed(2 * half_size, 2) + " m and " + Fixed(robot.maps.clearance_margin_m, 2) +
                            " m clearance each side, " + Fixed(kMinSweepRoomM, 2) +
                            " m to sweep each side of the hover point)");
    }
  }
  const Vector3d centre = (box.lo + box.hi) / 2;
  plan->ground_A = Vector3d(centre[0], centre[1], box.lo[2] + robot.geometry.wheel_radius_m);
  const double com_ground_z = plan->ground_A[2] + ComFromCentre_B(robot)[2];
  // Hover with the COM half way between one robot size over the floor and the ceiling room.
  const double z_low = com_ground_z + 2 * half_size + kMinSweepRoomM, z_high = box.hi[2] - room - kMinSweepRoomM;
  if (z_high < z_low) {
    throw ExcitationError("--box too small: z span " + Fixed(span[2], 2) + " m, the flight needs at least " +
                          Fixed(span[2] + z_low - z_high, 2) + " m (lift-off, " + Fixed(kMinSweepRoomM, 2) +
                          " m to sweep each side of the hover point, the robot's size and clearance below the top)");
  }
  const double hover_z = (z_low + z_high) / 2;
  plan->sweep.hover = Vector3d(centre[0], centre[1], hover_z);
  plan->takeoff_s = Round(M_PI * (hover_z - com_ground_z) / (2 * robot.planning.takeoff_climb_mps));
  plan->landing_s = Round((hover_z - com_ground_z) / robot.control.mode.landing_descent_mps + 0.5);
  return Vector3d(span[0] / 2 - room, span[1] / 2 - room, std::min(hover_z - z_low, z_high - hover_z) + kMinSweepRoomM);
}

// Each channel's harmonics (its band from its attitude loop's bandwidth, one grid f_0),
// Schroeder phases and time shift; the channels some unknown parameter needs are used.
void SetUpChannels(const robot::Robot& robot, const ExcitationOptions& options, const std::vector<std::string>& unknown,
                   Plan* plan, ExcitationDesign* design) {
  const auto& K = robot.control.aerial.attitude_p_1_s;
  const double bottom = 1 / (8 * M_PI), top = kBandTop / (2 * M_PI);
  const double band_lo[kChannelCount] = {K[1] * bottom, K[0] * bottom, std::max(K[0], K[1]) * bottom, K[2] * bottom};
  const double band_hi[kChannelCount] = {K[1] * top, K[0] * top, std::max(K[0], K[1]) * top, K[2] * top};
  const double f0 = *std::min_element(band_lo, band_lo + kChannelCount) / 2;
  design->period_s = 1 / f0;
  const double min_duration = design->period_s + 2 * kFadeS;
  if (!(options.sweep_duration_s >= min_duration)) {
    throw ExcitationError("--duration " + Fixed(options.sweep_duration_s, 1) + " s too short: the sweeps need at least " +
                          Fixed(std::ceil(min_duration * 10) / 10, 1) + " s (one period of the lowest harmonic, " +
                          Fixed(design->period_s, 2) + " s, and " + Fixed(kFadeS, 1) + " s fades in and out)");
  }
  plan->sweep.duration_s = Round(options.sweep_duration_s);
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> shift(0, design->period_s);
  for (int c = 0; c < kChannelCount; ++c) {
    const Part& part = Parts()[c];
    std::vector<std::string> wanted;
    for (const std::string& p : part.parameters) {
      if (Contains(unknown, p)) wanted.push_back(p);
    }
    Multisine& m = plan->sweep.channel[c];
    m.integrated = true;
    m.shift_s = shift(rng);
    std::vector<int> harmonics;
    for (int k = static_cast<int>(std::ceil(band_lo[c] / f0)); k * f0 <= band_hi[c] + 1e-9; ++k) {
      if (k % kChannelCount == c) harmonics.push_back(k);
    }
    const double N = static_cast<double>(harmonics.size());
    for (size_t j = 0; j < harmonics.size(); ++j) {
      m.omega_rad_s.push_back(2 * M_PI * harmonics[j] * f0);
      const double i = static_cast<double>(j + 1);
      m.phase_rad.push_back(-M_PI * i * (i - 1) / N);
    }
    plan->sweep.used[c] = !wanted.empty() && !harmonics.empty();
    if (!plan->sweep.used[c]) continue;
    ExcitationChannel channel;
    channel.name = part.name;
    channel.excites = part.excites;
    channel.parameters = wanted;
    for (int k : harmonics) channel.frequencies_hz.push_back(k * f0);
    design->channels.push_back(channel);
  }
}

// The first amplitudes: each channel's peak at its limit's target (x, y: the tilt; z: the
// rotors' thrust range, at most g / 2; yaw: half the body-rate limit, 1 rad) or its room.
void InitialAmplitudes(const robot::Robot& robot, const Vector3d& half_room, Plan* plan) {
  const double g = robot::kGravity;
  const double tilt = robot.control.aerial.max_tilt_deg * M_PI / 180;
  const int rotors = static_cast<int>(AirframeOf(robot).rotors.size());
  const double up = rotors * robot.rotors.max_thrust_n / robot.body.mass_kg - g;
  const double down = g - rotors * robot.rotors.min_thrust_n / robot.body.mass_kg;
  const double target[kChannelCount] = {g * std::tan(tilt) / std::sqrt(2.0), g * std::tan(tilt) / std::sqrt(2.0),
                                        std::min({up, down, 0.5 * g}), robot.control.aerial.max_rate_rad_s};
  for (int c = 0; c < kChannelCount; ++c) {
    Multisine& m = plan->sweep.channel[c];
    if (!plan->sweep.used[c]) continue;
    m.amplitude = 1;
    double peak = 0, peak_dd = 0;
    Peaks(m, plan->sweep.duration_s, &peak, &peak_dd);
    if (c < 3) {
      m.amplitude = std::min(target[c] / peak_dd, half_room[c] / peak);
    } else {
      // Yaw: its rate within the target, its angle within 1 rad.
      double peak_rate = 0;
      for (double t = 0; t <= plan->sweep.duration_s; t += 1 / (4 * kRateHz)) {
        double f, df, ddf;
        Faded(m, t, plan->sweep.duration_s, &f, &df, &ddf);
        peak_rate = std::max(peak_rate, std::abs(df));
      }
      m.amplitude = std::min(0.5 * target[c] / peak_rate, 1.0 / peak);
    }
  }
}

// Wheel steps: the largest speed up to planning.wheel_speed_mps whose travel fits in
// `room_x` each side of the start.
void PlanWheelSteps(const robot::Robot& robot, double room_x, Plan* plan, ExcitationDesign* design) {
  const double excursion = WheelExcursion(WheelSteps{1.0, WheelLevels(1.0)});  // at 1 m/s
  double v = std::min(robot.planning.wheel_speed_mps, room_x / excursion);
  if (v < kMinWheelStepMps) {
    design->notes.push_back("wheels.rolling_resistance: no wheel steps (the box's x span leaves under " +
                            Fixed(kMinWheelStepMps, 1) + " m/s for " + Fixed(kWheelHoldS, 0) + " s steps)");
    return;
  }
  for (int i = 0; i < 20; ++i) {  // the ramps make the travel grow a little faster than v
    if (WheelExcursion(WheelSteps{v, WheelLevels(v)}) <= room_x) break;
    v *= 0.95;
  }
  plan->wheel = WheelSteps{v, WheelLevels(v)};
  design->wheel_step_speed_mps = v;
}

// Each channel alone first (so that one channel's limit does not shrink another), then
// all together, shrunk by one factor; then the channels' figures.
void FitToLimits(const robot::Robot& robot, const ExcitationOptions& options, Plan* plan, ExcitationDesign* design) {
  const bool used[kChannelCount] = {plan->sweep.used[0], plan->sweep.used[1], plan->sweep.used[2], plan->sweep.used[3]};
  for (int c = 0; c < kChannelCount; ++c) {
    if (!used[c]) continue;
    for (int j = 0; j < kChannelCount; ++j) plan->sweep.used[j] = j == c;
    ShrinkToLimits(robot, options, plan, 1u << c, false, design);
  }
  for (int j = 0; j < kChannelCount; ++j) plan->sweep.used[j] = used[j];
  ShrinkToLimits(robot, options, plan, 0b1111, true, design);
  size_t ci = 0;
  for (int c = 0; c < kChannelCount; ++c) {
    if (!plan->sweep.used[c]) continue;
    ExcitationChannel& channel = design->channels[ci++];
    const Multisine& m = plan->sweep.channel[c];
    channel.amplitude = m.amplitude;
    Peaks(m, plan->sweep.duration_s, &channel.peak_excursion, &channel.peak_accel);
  }
}

}  // namespace

ExcitationDesign DesignExcitation(const robot::Robot& robot, const ExcitationOptions& options) {
  CheckParameterNames(options.unknown);
  const std::vector<std::string> unknown = options.unknown.empty() ? ExcitedParameterNames() : options.unknown;
  const bool rolls = robot.airframe.model == robot::AirframeModel::kBicopter;
  const bool wheel_steps = rolls && Contains(unknown, "wheels.rolling_resistance");
  ExcitationDesign design;
  Plan plan;
  const Vector3d half_room = PlaceFlight(robot, options.box, &plan);
  SetUpChannels(robot, options, unknown, &plan, &design);
  if (design.channels.empty() && !wheel_steps) {
    throw ExcitationError("no part of the flight excites the parameters given");
  }
  InitialAmplitudes(robot, half_room, &plan);
  if (wheel_steps) PlanWheelSteps(robot, half_room[0], &plan, &design);
  FitToLimits(robot, options, &plan, &design);
  for (int i = 0; i < 3; ++i) design.hover_com_m[i] = plan.sweep.hover[i];
  if (Contains(unknown, "geometry.rotor_height_m") && !rolls) {
    design.notes.push_back("geometry.rotor_height_m: a multirotor's vertical rotors make no torque with it; no part excites it");
  }
  return design;
}

}  // namespace capsule::sysid
