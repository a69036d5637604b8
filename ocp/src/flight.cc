#include "capsule/ocp/flight.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "collocation.h"
#include "path.h"

namespace capsule::ocp {
namespace {

using dynamics::AerialIndex;
constexpr int NX = AerialIndex::kStateSize, NU = AerialIndex::kInputSize;
using Vars = internal::KnotVariables<NX, NU>;
constexpr double kInf = 1e20;

const std::vector<std::string>& StateNames() {
  static const std::vector<std::string> names = {"x",  "y",  "z",  "v_x", "v_y", "v_z", "q_w", "q_x", "q_y",
                                                 "q_z", "w_x", "w_y", "w_z", "F_1", "F_2", "theta_1", "theta_2"};
  return names;
}

// f(x, u) of the aerial model with the servo's rate clamp replaced by its unclamped,
// smooth law (the clamp is a separate constraint, ServoRate).
struct AerialModel {
  static constexpr int kStates = NX, kInputs = NU;
  // Nonlinear in attitude, rates, thrusts, tilts and motor commands (thrust curve);
  // linear with constant coefficients in position, velocity (drag) and tilt commands.
  static constexpr int kHessianVars = 13;
  std::array<int, kHessianVars> HessianVariables() const {
    return {AerialIndex::kQuaternion, AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2,
            AerialIndex::kQuaternion + 3, AerialIndex::kRate, AerialIndex::kRate + 1, AerialIndex::kRate + 2,
            AerialIndex::kThrust, AerialIndex::kThrust + 1, AerialIndex::kTilt, AerialIndex::kTilt + 1,
            NX + AerialIndex::kMotorCommand, NX + AerialIndex::kMotorCommand + 1};
  }
  dynamics::AerialParams<double> params;
  double voltage_v;
  template <class T>
  Eigen::Matrix<T, NX, 1> operator()(const Eigen::Matrix<T, NX, 1>& x, const Eigen::Matrix<T, NU, 1>& u, int) const {
    const dynamics::AerialParams<T> p = params.Cast<T>();
    Eigen::Matrix<T, NX, 1> dx = dynamics::AerialDerivative<T>(p, x, u, T(voltage_v));
    for (int i = 0; i < 2; ++i) {
      dx[AerialIndex::kTilt + i] = (u[AerialIndex::kTiltCommand + i] - x[AerialIndex::kTilt + i]) / p.servo_time_constant_s;
    }
    return dx;
  }
};

struct ServoRate {
  static constexpr int kRows = 2;
  static constexpr int kHessianVars = 0;  // linear
  std::array<int, 0> HessianVariables() const { return {}; }
  double time_constant_s, limit_rad_s;
  std::vector<int> Depends() const {
    return {AerialIndex::kTilt, AerialIndex::kTilt + 1, NX + AerialIndex::kTiltCommand, NX + AerialIndex::kTiltCommand + 1};
  }
  template <class T>
  void operator()(const T* z, int, T* out) const {
    for (int i = 0; i < 2; ++i) out[i] = (z[NX + AerialIndex::kTiltCommand + i] - z[AerialIndex::kTilt + i]) / time_constant_s;
  }
  void Bounds(int, int, double* lo, double* hi) const {
    *lo = -limit_rad_s;
    *hi = limit_rad_s;
  }
  std::string RowName(int r) const { return r == 0 ? "servo 1 rate" : "servo 2 rate"; }
};

struct AttitudeTilt {
  static constexpr int kRows = 1;
  static constexpr int kHessianVars = 2;
  std::array<int, 2> HessianVariables() const { return {AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2}; }
  double cos_limit;
  std::vector<int> Depends() const { return {AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2}; }
  template <class T>
  void operator()(const T* z, int, T* out) const {
    const T qx = z[AerialIndex::kQuaternion + 1], qy = z[AerialIndex::kQuaternion + 2];
    out[0] = T(1) - T(2) * (qx * qx + qy * qy);
  }
  void Bounds(int, int, double* lo, double* hi) const {
    *lo = cos_limit;
    *hi = kInf;
  }
  std::string RowName(int) const { return "attitude tilt"; }
};

struct SpeedSquared {
  static constexpr int kRows = 1;
  static constexpr int kHessianVars = 3;
  std::array<int, 3> HessianVariables() const {
    return {AerialIndex::kVelocity, AerialIndex::kVelocity + 1, AerialIndex::kVelocity + 2};
  }
  double max_speed_mps;
  std::vector<int> Depends() const { return {AerialIndex::kVelocity, AerialIndex::kVelocity + 1, AerialIndex::kVelocity + 2}; }
  template <class T>
  void operator()(const T* z, int, T* out) const {
    const T* v = z + AerialIndex::kVelocity;
    out[0] = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  }
  void Bounds(int, int, double* lo, double* hi) const {
    *lo = -kInf;
    *hi = max_speed_mps * max_speed_mps;
  }
  std::string RowName(int) const { return "speed"; }
};

struct RotorPower {
  dynamics::AerialParams<double> params;
  double idle_w;
  // Velocity (inflow), attitude, thrusts and tilts.
  static constexpr int kHessianVars = 11;
  std::array<int, kHessianVars> HessianVariables() const {
    return {AerialIndex::kVelocity, AerialIndex::kVelocity + 1, AerialIndex::kVelocity + 2,
            AerialIndex::kQuaternion, AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2,
            AerialIndex::kQuaternion + 3, AerialIndex::kThrust, AerialIndex::kThrust + 1,
            AerialIndex::kTilt, AerialIndex::kTilt + 1};
  }
  template <class T>
  T operator()(const T* z, int) const {
    const Eigen::Matrix<T, NX, 1> x = Eigen::Map<const Eigen::Matrix<T, NX, 1>>(z);
    return T(idle_w) + dynamics::AerialRotorPower<T>(params.Cast<T>(), x);
  }
};

// d(p) >= c at every knot and at kClearanceSubsamples - 1 points between neighbouring
// knots, p = (1 - a) p_k + a p_{k+1} with a = m / kClearanceSubsamples (the setpoint
// stream interpolates positions linearly, and the field is not convex: between knots
// 0.1 s apart a cruise cut a corner of the wall by 3.5 cm with knots alone). The
// required clearance between knots is the smaller of its two knots'.
constexpr int kClearanceSubsamples = 8;

class Clearance : public ConstraintSet {
 public:
  Clearance(const Obstacles& obstacles, Vars v, std::vector<double> required)
      : obstacles_(obstacles), v_(v), required_(std::move(required)) {}
  std::string name() const override { return "obstacle clearance"; }
  int size() const override { return v_.intervals + 1 + v_.intervals * (kClearanceSubsamples - 1); }
  void Bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> hi) const override {
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      lo[r] = s.a == 0 ? required_[s.k] : std::min(required_[s.k], required_[s.k + 1]);
      hi[r] = kInf;
    }
  }
  void Evaluate(const VariableView& z, Eigen::Ref<Eigen::VectorXd> g) const override {
    const auto X = z(v_.x);
    Eigen::Vector3d grad;
    for (int r = 0; r < size(); ++r) g[r] = obstacles_.Distance(Point(X, At(r)), &grad);
  }
  std::vector<JacobianEntry> Structure(const Layout& l) const override {
    std::vector<JacobianEntry> e;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      for (int i = 0; i < 3; ++i) e.push_back({r, v_.XCol(l, s.k, AerialIndex::kPosition + i)});
      if (s.a > 0) {
        for (int i = 0; i < 3; ++i) e.push_back({r, v_.XCol(l, s.k + 1, AerialIndex::kPosition + i)});
      }
    }
    return e;
  }
  void Jacobian(const VariableView& z, double* values) const override {
    const auto X = z(v_.x);
    Eigen::Vector3d grad;
    int n = 0;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      obstacles_.Distance(Point(X, s), &grad);
      for (int i = 0; i < 3; ++i) values[n++] = (1 - s.a) * grad[i];
      if (s.a > 0) {
        for (int i = 0; i < 3; ++i) values[n++] = s.a * grad[i];
      }
    }
  }
  RowInfo Describe(int row) const override {
    const Sample s = At(row);
    return {s.a == 0 ? "clearance" : "clearance between knots", s.k};
  }
  // d2/dp2 of d((1 - a) p_k + a p_{k+1}): (1-a)^2 H on knot k, a^2 H on knot k+1 and
  // a (1-a) H between them (knot k+1's rows, knot k's columns: all below the diagonal).
  std::vector<HessianEntry> HessianStructure(const Layout& l) const override {
    std::vector<HessianEntry> e;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b <= a; ++b) e.push_back(internal::Lower(v_.XCol(l, s.k, a), v_.XCol(l, s.k, b)));
      }
      if (s.a == 0) continue;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b <= a; ++b) e.push_back(internal::Lower(v_.XCol(l, s.k + 1, a), v_.XCol(l, s.k + 1, b)));
      }
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) e.push_back(internal::Lower(v_.XCol(l, s.k + 1, a), v_.XCol(l, s.k, b)));
      }
    }
    return e;
  }
  void Hessian(const VariableView& z, const double* lambda, double* values) const override {
    const auto X = z(v_.x);
    int n = 0;
    for (int r = 0; r < size(); ++r) {
      const Sample s = At(r);
      const Eigen::Matrix3d H = lambda[r] * obstacles_.DistanceHessian(Point(X, s));
      const double w0 = 1 - s.a, w1 = s.a;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b <= a; ++b) values[n++] += w0 * w0 * H(a, b);
      }
      if (s.a == 0) continue;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b <= a; ++b) values[n++] += w1 * w1 * H(a, b);
      }
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) values[n++] += w0 * w1 * H(a, b);
      }
    }
  }

 private:
  // Row r: the knots first (a = 0), then the points between knots, interval-major.
  struct Sample {
    int k;
    double a;
  };
  Sample At(int r) const {
    if (r <= v_.intervals) return {r, 0.0};
    const int j = r - v_.intervals - 1;
    return {j / (kClearanceSubsamples - 1), static_cast<double>(j % (kClearanceSubsamples - 1) + 1) / kClearanceSubsamples};
  }
  template <class Xs>
  Eigen::Vector3d Point(const Xs& X, const Sample& s) const {
    const Eigen::Vector3d p0 = X.template segment<3>(s.k * NX);
    if (s.a == 0) return p0;
    return (1 - s.a) * p0 + s.a * Eigen::Vector3d(X.template segment<3>((s.k + 1) * NX));
  }
  const Obstacles& obstacles_;
  Vars v_;
  std::vector<double> required_;
};

}  // namespace

FlightProblem::FlightProblem(const robot::Robot& robot, const FlightSpec& spec, const OcpSettings& s,
                             const Obstacles& obstacles)
    : knots_(spec.knots) {
  using I = AerialIndex;
  if (spec.waypoints.size() < 2) throw std::invalid_argument("flight segment: fewer than two waypoints");
  if (knots_ < 3) throw std::invalid_argument("flight segment: fewer than three knots");
  if (!(spec.nominal_duration_s > 0)) throw std::invalid_argument("flight segment: nominal duration must be > 0");
  const int N = knots_ - 1;
  const dynamics::AerialParams<double> params = dynamics::AerialParamsFromRobot(robot);
  const double voltage = robot.battery.nominal_voltage_v;
  const double tilt_limit = robot.servos.tilt_limit_deg * M_PI / 180;
  const double hover = params.mass_kg * params.gravity_mps2 / 2;
  const double hover_cmd = dynamics::CommandForThrust(params.rotor, hover, voltage);

  // Warm start: along the polyline with a smooth rest-to-rest profile, hovering.
  const PolylinePath path(spec.waypoints);
  const double T0 = spec.nominal_duration_s;
  const Eigen::Vector4d q_start = spec.start.segment<4>(I::kQuaternion);
  const double yaw = dynamics::YawPitchRollFromQuaternion(q_start)[0];
  VariableSet X{"aerial states", Eigen::VectorXd(knots_ * NX), Eigen::VectorXd(knots_ * NX), Eigen::VectorXd(knots_ * NX)};
  VariableSet U{"aerial inputs", Eigen::VectorXd(knots_ * NU), Eigen::VectorXd(knots_ * NU), Eigen::VectorXd(knots_ * NU)};
  for (int k = 0; k < knots_; ++k) {
    const double tau = static_cast<double>(k) / N;
    const double sigma = tau * tau * (3 - 2 * tau), sigma_dot = 6 * tau * (1 - tau) / T0;
    dynamics::AerialState<double> x = dynamics::AerialState<double>::Zero();
    x.segment<3>(I::kPosition) = path.At(sigma * path.length());
    x.segment<3>(I::kVelocity) = path.Direction(sigma * path.length()) * sigma_dot * path.length();
    x.segment<4>(I::kQuaternion) = dynamics::QuaternionFromYawPitchRoll(yaw, 0, 0);
    x.segment<2>(I::kThrust).setConstant(hover);
    if (k == 0) x = spec.start;
    X.initial.segment<NX>(k * NX) = x;
    dynamics::AerialInput<double> u;
    u << hover_cmd, hover_cmd, 0, 0;
    U.initial.segment<NU>(k * NU) = u;

    Eigen::Matrix<double, NX, 1> lo, hi;
    lo.setConstant(-1e4);
    hi.setConstant(1e4);
    for (int i = 0; i < 2; ++i) {
      lo[I::kVelocity + i] = -s.max_air_speed_mps;
      hi[I::kVelocity + i] = s.max_air_speed_mps;
    }
    lo[I::kVelocity + 2] = -spec.max_descent_mps.value_or(s.max_climb_mps);
    hi[I::kVelocity + 2] = spec.max_ascent_mps.value_or(s.max_climb_mps);
    lo.segment<4>(I::kQuaternion).setConstant(-1.2);
    hi.segment<4>(I::kQuaternion).setConstant(1.2);
    lo.segment<3>(I::kRate).setConstant(-s.max_body_rate_rad_s);
    hi.segment<3>(I::kRate).setConstant(s.max_body_rate_rad_s);
    lo.segment<2>(I::kThrust).setConstant(params.rotor.min_thrust_n);
    hi.segment<2>(I::kThrust).setConstant(params.rotor.max_thrust_n);
    lo.segment<2>(I::kTilt).setConstant(-tilt_limit);
    hi.segment<2>(I::kTilt).setConstant(tilt_limit);
    if (k == 0) lo = hi = spec.start;
    if (k == N) {
      lo.segment<3>(I::kPosition) = hi.segment<3>(I::kPosition) = spec.waypoints.back();
      lo.segment<2>(I::kVelocity).setZero();
      hi.segment<2>(I::kVelocity).setZero();
      lo[I::kVelocity + 2] = spec.end_vz_min_mps;
      hi[I::kVelocity + 2] = spec.end_vz_max_mps;
      lo.segment<3>(I::kRate).setZero();
      hi.segment<3>(I::kRate).setZero();
      X.initial.segment<3>(I::kPosition + k * NX) = spec.waypoints.back();
      X.initial.segment<3>(I::kVelocity + k * NX) = Eigen::Vector3d(0, 0, 0.5 * (spec.end_vz_min_mps + spec.end_vz_max_mps));
    }
    X.lower.segment<NX>(k * NX) = lo;
    X.upper.segment<NX>(k * NX) = hi;
    U.lower.segment<NU>(k * NU) << 0, 0, -tilt_limit, -tilt_limit;
    U.upper.segment<NU>(k * NU) << 1, 1, tilt_limit, tilt_limit;
  }
  VariableSet D{"duration", Eigen::VectorXd::Constant(1, 0.25 * T0), Eigen::VectorXd::Constant(1, 4 * T0),
                Eigen::VectorXd::Constant(1, T0)};
  x_ = problem_.AddVariables(std::move(X));
  u_ = problem_.AddVariables(std::move(U));
  duration_ = problem_.AddVariables(std::move(D));
  const Vars v{x_, u_, duration_, N};

  // Clearance: the setting, or what the plan itself had where it starts on the ground.
  clearance_.resize(knots_);
  const Eigen::VectorXd& X0 = problem_.variable_sets()[x_.id].initial;
  Eigen::Vector3d grad;
  for (int k = 0; k < knots_; ++k) {
    clearance_[k] = s.clearance_m;
    if (spec.clearance_from_plan) {
      clearance_[k] = std::min(s.clearance_m, obstacles.Distance(X0.segment<3>(k * NX), &grad) - 0.02);
    }
  }

  problem_.AddConstraints(std::make_unique<internal::TrapezoidDefects<AerialModel>>(AerialModel{params, voltage}, v, StateNames()));
  problem_.AddConstraints(std::make_unique<internal::KnotConstraints<ServoRate, NX, NU>>(
      "servo rate", ServoRate{params.servo_time_constant_s, params.servo_rate_limit_rad_s}, v, 0, N));
  problem_.AddConstraints(std::make_unique<internal::KnotConstraints<AttitudeTilt, NX, NU>>(
      "attitude", AttitudeTilt{std::cos(s.max_attitude_tilt_rad)}, v, 1, N));
  problem_.AddConstraints(std::make_unique<internal::KnotConstraints<SpeedSquared, NX, NU>>(
      "speed", SpeedSquared{s.max_air_speed_mps}, v, 1, N - 1));
  if (!obstacles.empty()) problem_.AddConstraints(std::make_unique<Clearance>(obstacles, v, clearance_));

  const dynamics::PowerParams<double> power = dynamics::PowerParamsFromRobot(robot);
  problem_.AddCost(std::make_unique<internal::IntegratedPower<RotorPower, NX, NU>>(RotorPower{params, power.IdlePower()}, v));
  if (s.time_weight_j_per_s > 0) problem_.AddCost(std::make_unique<internal::TimeCost>(duration_, s.time_weight_j_per_s));
  Eigen::VectorXd w(NU);
  w << s.motor_rate_weight_j, s.motor_rate_weight_j, s.tilt_rate_weight_j_per_rad2, s.tilt_rate_weight_j_per_rad2;
  problem_.AddCost(std::make_unique<internal::InputRateCost>(u_, NU, w));
}

FlightKnots FlightProblem::Decode(const Eigen::VectorXd& z) const {
  const VariableView view(problem_.layout(), z.data());
  FlightKnots out;
  out.duration_s = view(duration_)[0];
  const auto X = view(x_), U = view(u_);
  for (int k = 0; k < knots_; ++k) {
    out.t_s.push_back(out.duration_s * k / (knots_ - 1));
    out.x.push_back(X.segment<NX>(k * NX));
    out.u.push_back(U.segment<NU>(k * NU));
  }
  return out;
}

double FlightEnergy(const robot::Robot& robot, const FlightKnots& knots) {
  const dynamics::AerialParams<double> params = dynamics::AerialParamsFromRobot(robot);
  const dynamics::PowerParams<double> power = dynamics::PowerParamsFromRobot(robot);
  double e = 0;
  for (size_t k = 0; k + 1 < knots.x.size(); ++k) {
    const double p0 = dynamics::AerialElectricalPower(params, power, knots.x[k]);
    const double p1 = dynamics::AerialElectricalPower(params, power, knots.x[k + 1]);
    e += 0.5 * (p0 + p1) * (knots.t_s[k + 1] - knots.t_s[k]);
  }
  return e;
}

}  // namespace capsule::ocp
