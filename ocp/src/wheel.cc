#include "capsule/ocp/wheel.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "capsule/ocp/wheel_contact.h"
#include "chord_clearance.h"
#include "collocation.h"
#include "ground_profile.h"
#include "path.h"
#include "wheel_contact_rows.h"

namespace capsule::ocp {
namespace {

using dynamics::WheelIndex;
constexpr int NX = WheelIndex::kStateSize, NU = WheelIndex::kInputSize;
using Vars = internal::KnotVariables<NX, NU>;

const std::vector<std::string>& StateNames() {
  static const std::vector<std::string> names = {"x", "y", "yaw", "pitch", "alpha_1", "alpha_2", "speed", "yaw rate", "pitch rate"};
  return names;
}

// Pitch at rest on slope beta (wheel.h), templated for the slope's derivatives.
template <class T>
T RestPitchAt(const dynamics::WheelParams<double>& p, const T& slope_rad) {
  using std::asin;
  using std::sin;
  T s = T(p.total_mass_kg * p.wheel_radius_m / (p.body_mass_kg * p.body_com_distance_m)) * sin(slope_rad);
  if (s > T(1)) s = T(1);
  if (s < T(-1)) s = T(-1);
  return asin(s) - T(p.body_com_angle_rad);
}

struct WheelModel {
  static constexpr int kStates = NX, kInputs = NU;
  // Nonlinear in the axle position (through the slope under the knot), heading, pitch,
  // speed (rolling resistance), the rates and the wheel commands (torques over the
  // pitch-dependent mass matrix); not in the servo angles.
  static constexpr int kHessianVars = 9;
  std::array<int, kHessianVars> HessianVariables() const {
    return {WheelIndex::kX,     WheelIndex::kY,       WheelIndex::kYaw, WheelIndex::kPitch, WheelIndex::kSpeed,
            WheelIndex::kYawRate, WheelIndex::kPitchRate, NX,             NX + 1};
  }
  dynamics::WheelParams<double> params;
  std::shared_ptr<const internal::WheelGround> ground;
  template <class T>
  Eigen::Matrix<T, NX, 1> operator()(const Eigen::Matrix<T, NX, 1>& x, const Eigen::Matrix<T, NU, 1>& u, int k) const {
    dynamics::WheelEnvironment<T> env;
    env.slope_rad = ground->Slope<T>(x[WheelIndex::kX], x[WheelIndex::kY], k);
    return dynamics::WheelDerivative<T>(params.Cast<T>(), x, u, env);
  }

  // sum_i mu_i d2 f_i / dz_s dz_t over HessianVariables() (H, both triangles), by the
  // chain rule through y = (beta, psi, delta, s_dot, delta_dot, tau_1 + tau_2), of which
  // the rows that are nonlinear (the equations of dynamics::WheelDerivative, rotors off)
  // are functions only:
  //   x, y rows s_dot cos(beta) (cos psi, sin psi); speed and pitch-rate rows functions
  //   of (beta, delta, s_dot, delta_dot, tau_sum) (the yaw rate cancels in the torque
  //   sum); yaw, pitch, servo and yaw-rate rows linear in the state and in the servo
  //   torques, which are piecewise linear (clamps): no second derivative.
  // So H = A^T H_y A + (dF/dbeta) d2 beta/dz2 with F = sum_i mu_i f_i(y), A = dy/dz
  // (beta's row and Hessian from a Jet2<2> over the ground profile in (x, y); the
  // torque sum's row from a Jet over ServoTorque, clamps included) and H_y from one
  // Jet2<6> pass: cheaper than a Jet2<9> pass over the whole model (ocp_jacobian_test
  // checks the result against finite differences).
  void WeightedHessian(const double* z, int k, const double* mu, Eigen::Matrix<double, kHessianVars, kHessianVars>* H) const {
    using I = WheelIndex;
    H->setZero();
    // Positions in HessianVariables(): x 0, y 1, psi 2, delta 3, s_dot 4, psi_dot 5,
    // delta_dot 6, u 7-8.
    using J2b = internal::Jet2<2>;
    const std::array<int, 2> pvars = {0, 1};
    const double p0[2] = {z[I::kX], z[I::kY]};
    J2b pj[2];
    internal::SeedSecondOrder<2, 2>(p0, pvars, pj);
    const J2b beta2 = ground->Slope<J2b>(pj[0], pj[1], k);

    using Jet = ceres::Jet<double, kHessianVars>;
    const auto vars = HessianVariables();
    Eigen::Matrix<Jet, NX, 1> xj;
    Eigen::Matrix<Jet, NU, 1> uj;
    for (int i = 0; i < NX; ++i) xj[i] = Jet(z[i]);
    for (int j = 0; j < NU; ++j) uj[j] = Jet(z[NX + j]);
    for (int a = 0; a < kHessianVars; ++a) {
      if (vars[a] < NX) {
        xj[vars[a]].v[a] = 1;
      } else {
        uj[vars[a] - NX].v[a] = 1;
      }
    }
    const dynamics::Vec2<Jet> tau = dynamics::ServoTorque<Jet>(params.Cast<Jet>(), xj, uj);
    const Jet tau_sum = tau[0] + tau[1];
    Eigen::Matrix<double, 6, kHessianVars> A = Eigen::Matrix<double, 6, kHessianVars>::Zero();
    for (int a = 0; a < 2; ++a) A(0, a) = beta2.v[a].a;
    A(1, 2) = A(2, 3) = A(3, 4) = A(4, 6) = 1;
    A.row(5) = tau_sum.v.transpose();

    using J2 = internal::Jet2<6>;
    const std::array<int, 6> yvars = {0, 1, 2, 3, 4, 5};
    const double y0[6] = {beta2.a.a, z[I::kYaw], z[I::kPitch], z[I::kSpeed], z[I::kPitchRate], tau_sum.a};
    J2 y[6];
    internal::SeedSecondOrder<6, 6>(y0, yvars, y);
    J2 speed_dot, pitch_acc;
    SpeedAndPitchRates<J2>(params.Cast<J2>(), y[0], y[2], y[3], y[4], y[5], &speed_dot, &pitch_acc);
    const J2 ground_speed = y[3] * cos(y[0]);
    const J2 F = T2(mu[I::kX]) * ground_speed * cos(y[1]) + T2(mu[I::kY]) * ground_speed * sin(y[1]) +
                 T2(mu[I::kSpeed]) * speed_dot + T2(mu[I::kPitchRate]) * pitch_acc;
    Eigen::Matrix<double, 6, 6> Hy;
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b < 6; ++b) Hy(a, b) = F.v[a].v[b];
    }
    *H += A.transpose() * Hy * A;
    const double dF_dbeta = F.v[0].a;
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) (*H)(a, b) += dF_dbeta * beta2.v[a].v[b];
    }
  }

  // The speed and pitch-rate rows of dynamics::WheelDerivative (rotors off) as functions
  // of the slope beta, pitch delta, speed s_dot, pitch rate delta_dot and the servo
  // torque sum.
  template <class T>
  static void SpeedAndPitchRates(const dynamics::WheelParams<T>& p, const T& beta, const T& delta, const T& speed,
                                 const T& pitch_rate, const T& tau_sum, T* speed_dot, T* pitch_acc) {
    const dynamics::Vec2<T> acc =
        dynamics::WheelAccelerations(p, beta, delta, speed, pitch_rate, tau_sum, dynamics::Vec2<T>(T(0), T(0)));
    *speed_dot = acc[0];
    *pitch_acc = acc[1];
  }

 private:
  static internal::Jet2<6> T2(double v) { return internal::Jet2<6>(internal::InnerJet<6>(v)); }
};

// The pitch within max_pitch of the rest pitch on the slope under the knot (at the last
// knot: at rest pitch, balanced), delta - delta_rest(beta(x, y)); nonlinear in the
// position through the slope.
struct PitchLimit {
  static constexpr int kRows = 1;
  static constexpr int kHessianVars = 2;
  std::array<int, 2> HessianVariables() const { return {WheelIndex::kX, WheelIndex::kY}; }
  dynamics::WheelParams<double> params;
  std::shared_ptr<const internal::WheelGround> ground;
  double max_pitch_rad;
  int last_knot;
  std::vector<int> Depends() const { return {WheelIndex::kX, WheelIndex::kY, WheelIndex::kPitch}; }
  template <class T>
  void operator()(const T* z, int k, T* out) const {
    const T beta = ground->Slope<T>(z[WheelIndex::kX], z[WheelIndex::kY], k);
    out[0] = z[WheelIndex::kPitch] - RestPitchAt(params, beta);
  }
  void Bounds(int k, int, double* lo, double* hi) const {
    *lo = k == last_knot ? 0.0 : -max_pitch_rad;
    *hi = k == last_knot ? 0.0 : max_pitch_rad;
  }
  std::string RowName(int) const { return "pitch from rest"; }
};

// The servos' torque-speed curve (dynamics/wheel_model.h, ServoTorqueRange), linear in
// the torque tau_i = K (omega_cmd_i - w_i) and the relative speed w_i:
//   |tau_i| <= tau_s  and  |tau_i + (tau_s / w_0) w_i| <= tau_s.
struct ServoTorqueLimit {
  static constexpr int kRows = 4;
  static constexpr int kHessianVars = 0;  // linear
  std::array<int, 0> HessianVariables() const { return {}; }
  dynamics::WheelParams<double> params;
  std::vector<int> Depends() const {
    return {WheelIndex::kSpeed, WheelIndex::kYawRate, WheelIndex::kPitchRate, NX, NX + 1};
  }
  template <class T>
  void operator()(const T* z, int, T* out) const {
    const Eigen::Matrix<T, NX, 1> x = Eigen::Map<const Eigen::Matrix<T, NX, 1>>(z);
    const dynamics::Vec2<T> rel = dynamics::ServoRelativeSpeed<T>(params.Cast<T>(), x);
    const double slope = params.servo_torque_limit_n_m / params.servo_speed_limit_rad_s;
    for (int i = 0; i < 2; ++i) {
      out[i] = T(params.servo_gain_n_m_s) * (z[NX + i] - rel[i]);
      out[2 + i] = out[i] + T(slope) * rel[i];
    }
  }
  void Bounds(int, int, double* lo, double* hi) const {
    *lo = -params.servo_torque_limit_n_m;
    *hi = params.servo_torque_limit_n_m;
  }
  std::string RowName(int r) const {
    static const char* names[] = {"servo 1 torque", "servo 2 torque", "servo 1 torque-speed curve",
                                  "servo 2 torque-speed curve"};
    return names[r];
  }
};

struct Corridor {
  static constexpr int kRows = 1;
  static constexpr int kHessianVars = 0;  // linear
  std::array<int, 0> HessianVariables() const { return {}; }
  std::vector<Eigen::Vector2d> point, normal;
  double half_width_m;
  std::vector<int> Depends() const { return {WheelIndex::kX, WheelIndex::kY}; }
  template <class T>
  void operator()(const T* z, int k, T* out) const {
    out[0] = T(normal[k][0]) * (z[WheelIndex::kX] - T(point[k][0])) + T(normal[k][1]) * (z[WheelIndex::kY] - T(point[k][1]));
  }
  void Bounds(int, int, double* lo, double* hi) const {
    *lo = -half_width_m;
    *hi = half_width_m;
  }
  std::string RowName(int) const { return "corridor"; }
};

// The take-off stop at the last knot: p_N = e + sigma d (lateral offset zero, sigma in
// its window) and delta_N + alpha_N,i = A_i. Linear.
struct TakeoffStop {
  static constexpr int kRows = 4;
  static constexpr int kHessianVars = 0;
  Eigen::Vector2d end, direction;
  double sigma_min_m, sigma_max_m;
  double target_rad[2];
  std::array<int, 0> HessianVariables() const { return {}; }
  std::vector<int> Depends() const {
    return {WheelIndex::kX, WheelIndex::kY, WheelIndex::kPitch, WheelIndex::kServo, WheelIndex::kServo + 1};
  }
  template <class T>
  void operator()(const T* z, int, T* out) const {
    const T dx = z[WheelIndex::kX] - T(end[0]), dy = z[WheelIndex::kY] - T(end[1]);
    out[0] = T(direction[0]) * dy - T(direction[1]) * dx;
    out[1] = T(direction[0]) * dx + T(direction[1]) * dy;
    for (int i = 0; i < 2; ++i) out[2 + i] = z[WheelIndex::kPitch] + z[WheelIndex::kServo + i] - T(target_rad[i]);
  }
  void Bounds(int, int r, double* lo, double* hi) const {
    if (r == 1) {
      *lo = sigma_min_m;
      *hi = sigma_max_m;
    } else {
      *lo = *hi = 0;
    }
  }
  std::string RowName(int r) const {
    static const char* names[] = {"take-off stop lateral", "take-off stop along", "rotor 1 vertical", "rotor 2 vertical"};
    return names[r];
  }
};

// dynamics::WheelElectricalPower with its kink max(tau w, 0) replaced by a softplus,
// eps ln(1 + exp(tau w / eps)) with eps = kSoftplusW (at most eps ln 2 = 0.035 W above
// the model, at tau w = 0): the L-BFGS iterations stall on the kink otherwise.
constexpr double kSoftplusW = 0.05;

template <class T>
T SmoothServoPower(const dynamics::PowerParams<double>& p, const T& torque, const T& speed) {
  using std::exp;
  using std::log;
  const T mech = torque * speed;
  const T x = mech / T(kSoftplusW);
  const T drive = x > T(30) ? mech : T(kSoftplusW) * log(T(1) + exp(x));
  const T current = torque / T(p.servo_torque_constant_n_m_per_a);
  return drive / T(p.servo_gear_efficiency) + current * current * T(p.servo_resistance_ohm);
}

struct WheelPower {
  dynamics::WheelParams<double> params;
  dynamics::PowerParams<double> power;
  // Torques and relative speeds: speed, yaw rate, pitch rate, wheel commands.
  static constexpr int kHessianVars = 5;
  std::array<int, kHessianVars> HessianVariables() const {
    return {WheelIndex::kSpeed, WheelIndex::kYawRate, WheelIndex::kPitchRate, NX, NX + 1};
  }
  template <class T>
  T operator()(const T* z, int) const {
    const Eigen::Matrix<T, NX, 1> x = Eigen::Map<const Eigen::Matrix<T, NX, 1>>(z);
    const Eigen::Matrix<T, NU, 1> u = Eigen::Map<const Eigen::Matrix<T, NU, 1>>(z + NX);
    const dynamics::WheelParams<T> p = params.Cast<T>();
    const dynamics::Vec2<T> tau = dynamics::ServoTorque<T>(p, x, u);
    const dynamics::Vec2<T> rel = dynamics::ServoRelativeSpeed<T>(p, x);
    return T(power.IdlePower()) + SmoothServoPower(power, tau[0], rel[0]) + SmoothServoPower(power, tau[1], rel[1]);
  }
};

}  // namespace

double RestPitch(const dynamics::WheelParams<double>& p, double slope_rad) { return RestPitchAt(p, slope_rad); }

namespace {

// Knot k's state bounds around its warm start x: the path limits, the start fixed, at
// the end at rest, at the last waypoint or, before a take-off, free within a box around
// it (TakeoffStop). The pitch's limit and the end's balance (zero rates alone left a
// lean of up to max_pitch with the pendulum still accelerating) are relative to the rest
// pitch on the slope under the solved knot: PitchLimit; the bound here only keeps the
// body above the ground.
void WheelStateBounds(const WheelSpec& spec, const OcpParams& p, const OcpSettings& s, int k, int N,
                      const dynamics::WheelState<double>& x, Eigen::Matrix<double, NX, 1>* lo,
                      Eigen::Matrix<double, NX, 1>* hi) {
  using I = WheelIndex;
  lo->setConstant(-1e4);
  hi->setConstant(1e4);
  (*lo)[I::kPitch] = -M_PI / 2;
  (*hi)[I::kPitch] = M_PI / 2;
  (*lo)[I::kSpeed] = -s.max_wheel_speed_mps;
  (*hi)[I::kSpeed] = s.max_wheel_speed_mps;
  (*lo)[I::kYawRate] = -s.max_yaw_rate_rad_s;
  (*hi)[I::kYawRate] = s.max_yaw_rate_rad_s;
  (*lo)[I::kPitchRate] = -5;
  (*hi)[I::kPitchRate] = 5;
  if (k == 0) *lo = *hi = x;
  if (k < N) return;
  const Eigen::Vector2d& end = spec.waypoints.back();
  const double reach = spec.end_rotors_vertical ? 2 * M_PI * p.wheel.wheel_radius_m + 0.1 : 0.0;
  for (int i = 0; i < 2; ++i) {
    (*lo)[I::kX + i] = end[i] - reach;
    (*hi)[I::kX + i] = end[i] + reach;
  }
  (*lo)[I::kSpeed] = (*hi)[I::kSpeed] = 0;
  (*lo)[I::kYawRate] = (*hi)[I::kYawRate] = 0;
  (*lo)[I::kPitchRate] = (*hi)[I::kPitchRate] = 0;
}

// The variables with their bounds and warm start (along the polyline with a smooth
// rest-to-rest profile, heading along it, balanced at the rest pitch of the slope under
// each knot), the ground under the knots and the corridor around the warm start's knots.
struct WheelStart {
  VariableSet x, u;
  std::shared_ptr<internal::WheelGround> ground;
  Corridor corridor;
};

// The distance along the surface from the path's start to planar arc u_m: the integral
// of sqrt(1 + tan^2 beta) du over the ground profile's slope along the path, in steps of
// at most kSurfaceStepM. The wheels turn by it (the speed is along the surface).
constexpr double kSurfaceStepM = 0.02;
double SurfaceArc(const internal::GroundProfile& profile, const PolylinePath& path, double u_m) {
  if (profile.flat() || !(u_m > 0)) return std::max(u_m, 0.0);
  const int steps = static_cast<int>(std::ceil(u_m / kSurfaceStepM));
  const double du = u_m / steps;
  double surface = 0;
  for (int i = 0; i < steps; ++i) {
    const double u = (i + 0.5) * du;
    const Eigen::Vector3d d = path.Direction(u);
    double gx, gy;
    profile.Gradient(u, &gx, &gy);
    const double tan_beta = d.head<2>().norm() > 1e-9 ? gx * d[0] + gy * d[1] : 0.0;
    surface += du * std::sqrt(1 + tan_beta * tan_beta);
  }
  return surface;
}

WheelStart WheelVariables(const OcpParams& p, const WheelSpec& spec, const OcpSettings& s, const PolylinePath& path) {
  using I = WheelIndex;
  const int knots = spec.knots, N = knots - 1;
  const double L = path.length(), r = p.wheel.wheel_radius_m;
  WheelStart w{internal::SizedVariables("wheel states", knots * NX), internal::SizedVariables("wheel inputs", knots * NU),
               std::make_shared<internal::WheelGround>(), Corridor{{}, {}, p.corridor_half_width_m}};
  w.ground->profile = internal::GroundProfile(path, spec.slope);
  double previous_yaw = spec.start_yaw_rad;
  for (int k = 0; k < knots; ++k) {
    const internal::RestToRest rr = internal::RestToRestAt(k, N, spec.nominal_duration_s);
    const double arc = rr.sigma * L;
    const Eigen::Vector3d at = path.At(arc), d = path.Direction(arc);
    const Eigen::Vector3d dir = d.norm() > 0 ? d : path.Direction(0);
    w.ground->arcs.push_back({at.head<2>(), dir.head<2>(), arc});
    double yaw = k == 0 || d.head<2>().norm() < 1e-9 ? spec.start_yaw_rad : std::atan2(d[1], d[0]);
    if (k > 0) yaw = previous_yaw + dynamics::WrapAngle(yaw - previous_yaw);  // no 2 pi jumps
    previous_yaw = yaw;
    dynamics::WheelState<double> x = dynamics::WheelState<double>::Zero();
    x[I::kX] = at[0];
    x[I::kY] = at[1];
    x[I::kYaw] = yaw;
    x[I::kPitch] = RestPitch(p.wheel, w.ground->Slope(at[0], at[1], k));
    x[I::kServo] = x[I::kServo + 1] = SurfaceArc(w.ground->profile, path, arc) / r - x[I::kPitch];
    x[I::kSpeed] = rr.sigma_dot * L;
    w.x.initial.segment<NX>(k * NX) = x;
    w.u.initial.segment<NU>(k * NU) = dynamics::ServoRelativeSpeed(p.wheel, x);
    w.corridor.point.push_back(at.head<2>());
    w.corridor.normal.emplace_back(-dir[1], dir[0]);
    Eigen::Matrix<double, NX, 1> lo, hi;
    WheelStateBounds(spec, p, s, k, N, x, &lo, &hi);
    w.x.lower.segment<NX>(k * NX) = lo;
    w.x.upper.segment<NX>(k * NX) = hi;
    w.u.lower.segment<NU>(k * NU).setConstant(-p.wheel.servo_speed_limit_rad_s);
    w.u.upper.segment<NU>(k * NU).setConstant(p.wheel.servo_speed_limit_rad_s);
  }
  return w;
}

// The take-off stop on the last piece of the path, from the warm start's last state xN:
// each rotor's angle from vertical there and the multiple of 2 pi within the window's
// reach (rolling sigma turns it by sigma / r).
TakeoffStop TakeoffStopOf(const WheelSpec& spec, const PolylinePath& path, const Eigen::Matrix<double, NX, 1>& xN,
                          double wheel_radius_m) {
  const double r = wheel_radius_m;
  TakeoffStop stop;
  stop.end = spec.waypoints.back();
  const Eigen::Vector3d d = path.Direction(path.length());
  stop.direction = d.head<2>().norm() > 1e-9 ? Eigen::Vector2d(d.head<2>().normalized()) : Eigen::Vector2d(1, 0);
  stop.sigma_max_m = kTakeoffShiftAheadM;
  stop.sigma_min_m = kTakeoffShiftAheadM - 2 * M_PI * r;
  for (int i = 0; i < 2; ++i) {
    const double gamma = xN[WheelIndex::kPitch] + xN[WheelIndex::kServo + i];
    stop.target_rad[i] = 2 * M_PI * std::floor((gamma + stop.sigma_max_m / r) / (2 * M_PI));
  }
  return stop;
}

// The clearance rows (chord_clearance.h): the free knots (the start is fixed; the end
// too unless it is a take-off stop) and the points of every chord; at and next to the
// ends at most the plan end's own distance less 2 cm.
std::unique_ptr<ConstraintSet> ClearanceRows(const OcpParams& p, const WheelSpec& spec, const Obstacles& obstacles,
                                             const Vars& v) {
  const int N = v.intervals;
  const int last_knot = spec.end_rotors_vertical ? N : N - 1;
  Eigen::Vector3d grad;
  auto at_end = [&](const Eigen::Vector2d& e) {
    return std::min(p.clearance_m, obstacles.Distance(Eigen::Vector3d(e[0], e[1], 0), &grad) - 0.02);
  };
  const double start_m = at_end(spec.waypoints.front()), end_m = at_end(spec.waypoints.back());
  std::vector<double> required;
  for (int k = 1; k <= last_knot; ++k) required.push_back(k == N ? end_m : p.clearance_m);
  for (int k = 0; k < N; ++k) required.push_back(k == 0 ? start_m : k == N - 1 ? end_m : p.clearance_m);
  return std::make_unique<internal::ChordClearance<2, NX, NU, dynamics::WheelIndex::kX>>(obstacles, v, 1, last_knot,
                                                                                     std::move(required));
}

}  // namespace

WheelProblem::WheelProblem(const OcpParams& p, const WheelSpec& spec, const OcpSettings& s)
    : knots_(spec.knots), wheel_params_(p.wheel) {
  internal::CheckSegmentSpec("wheel", spec.waypoints.size(), knots_, spec.nominal_duration_s);
  const int N = knots_ - 1;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& w : spec.waypoints) pts.emplace_back(w[0], w[1], 0);
  const PolylinePath path(pts);
  WheelStart start = WheelVariables(p, spec, s, path);
  ground_ = start.ground;
  const Eigen::Matrix<double, NX, 1> xN = start.x.initial.segment<NX>(N * NX);
  x_ = problem_.AddVariables(std::move(start.x));
  u_ = problem_.AddVariables(std::move(start.u));
  duration_ = problem_.AddVariables(internal::DurationVariable(spec.nominal_duration_s));
  const Vars v{x_, u_, duration_, N};
  problem_.AddConstraints(std::make_unique<internal::TrapezoidDefects<WheelModel>>(WheelModel{p.wheel, ground_}, v, StateNames()));
  problem_.AddConstraints(std::make_unique<internal::KnotConstraints<PitchLimit, NX, NU>>(
      "pitch from rest", PitchLimit{p.wheel, ground_, p.max_pitch_rad, N}, v, 1, N));
  problem_.AddConstraints(std::make_unique<internal::KnotConstraints<ServoTorqueLimit, NX, NU>>(
      "servo torque", ServoTorqueLimit{p.wheel}, v, 0, N));
  problem_.AddConstraints(
      std::make_unique<internal::KnotConstraints<Corridor, NX, NU>>("corridor", start.corridor, v, 1, N - 1));
  if (s.wheel_contact_limits) {
    const double min_normal_n = MinWheelNormalForce(p, s);
    problem_.AddConstraints(std::make_unique<internal::KnotConstraints<internal::WheelContact, NX, NU>>(
        "wheel contact", internal::WheelContact{p.wheel, ground_, min_normal_n, p.friction_coefficient}, v, 0, N));
  }
  if (s.wheel_clearance_rows && spec.obstacles && !spec.obstacles->empty()) {
    problem_.AddConstraints(ClearanceRows(p, spec, *spec.obstacles, v));
  }
  if (spec.end_rotors_vertical) {
    problem_.AddConstraints(std::make_unique<internal::KnotConstraints<TakeoffStop, NX, NU>>(
        "take-off stop", TakeoffStopOf(spec, path, xN, p.wheel.wheel_radius_m), v, N, N));
  }
  problem_.AddCost(std::make_unique<internal::IntegratedPower<WheelPower, NX, NU>>(WheelPower{p.wheel, p.power}, v));
  if (s.time_weight_j_per_s > 0) problem_.AddCost(std::make_unique<internal::TimeCost>(duration_, s.time_weight_j_per_s));
  problem_.AddCost(std::make_unique<internal::InputRateCost>(
      u_, NU, Eigen::VectorXd::Constant(NU, s.wheel_rate_weight_j_s2_per_rad2)));
}

WheelKnots WheelProblem::Decode(const Eigen::VectorXd& z) const {
  WheelKnots out;
  internal::DecodeKnots(problem_.layout(), Vars{x_, u_, duration_, knots_ - 1}, z, &out);
  for (size_t k = 0; k < out.x.size(); ++k) {
    const auto& x = out.x[k];
    out.slope_rad.push_back(ground_->Slope(x[WheelIndex::kX], x[WheelIndex::kY], static_cast<int>(k)));
    double zk[NX + NU];
    std::copy(x.data(), x.data() + NX, zk);
    std::copy(out.u[k].data(), out.u[k].data() + NU, zk + NX);
    const internal::WheelContactForces<double> c = internal::ContactForcesAt(wheel_params_, *ground_, zk, static_cast<int>(k));
    out.normal_n.push_back(c.normal_n);
    out.friction_n.push_back(c.friction_n);
  }
  return out;
}

SolverOptions WheelSolverOptions(const WheelSpec& spec, const SolverOptions& options) {
  SolverOptions o = options;
  if (spec.slope) o.negative_curvature_tolerance = 0;
  return o;
}

WheelSolution SolveWheel(const OcpParams& p, const WheelSpec& spec, const OcpSettings& s) {
  const WheelProblem problem(p, spec, s);
  WheelSolution out;
  out.solved = Solve(problem.problem(), WheelSolverOptions(spec, s.solver));
  out.knots = problem.Decode(out.solved.z);
  out.variables = problem.problem().num_variables();
  out.constraints = problem.problem().num_constraints();
  return out;
}

double WheelEnergy(const OcpParams& p, const WheelKnots& knots) {
  return internal::TrapezoidEnergy(knots, [&](const auto& x, const auto& u) {
    return dynamics::WheelElectricalPower(p.wheel, p.power, x, u);
  });
}

}  // namespace capsule::ocp
