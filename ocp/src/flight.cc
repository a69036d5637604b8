#include "capsule/ocp/flight.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "chord_clearance.h"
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

// R(q) of dynamics::RotationFromQuaternion (quadratic in q, unnormalised q allowed) with
// its derivatives dR/dq_s = sum_u q_u d2R/dq_s dq_u and the constant second derivatives,
// by polarisation of the quadratic part Q(q) = R(q) - R(0):
// d2R/dq_s dq_u = Q(e_s + e_u) - Q(e_s) - Q(e_u) (s != u), 2 Q(e_s) (s = u).
struct RotationDerivatives {
  explicit RotationDerivatives(const double* q) {
    static const std::array<std::array<Eigen::Matrix3d, 4>, 4> kSecond = [] {
      using dynamics::Vec4;
      const Eigen::Matrix3d R0 = dynamics::RotationFromQuaternion<double>(Vec4<double>::Zero());
      auto Q = [&R0](const Vec4<double>& e) { return Eigen::Matrix3d(dynamics::RotationFromQuaternion<double>(e) - R0); };
      std::array<std::array<Eigen::Matrix3d, 4>, 4> dd;
      for (int s = 0; s < 4; ++s) {
        for (int u = 0; u < 4; ++u) {
          const Vec4<double> es = Vec4<double>::Unit(s), eu = Vec4<double>::Unit(u);
          dd[s][u] = s == u ? Eigen::Matrix3d(2 * Q(es)) : Eigen::Matrix3d(Q(es + eu) - Q(es) - Q(eu));
        }
      }
      return dd;
    }();
    R = dynamics::RotationFromQuaternion<double>(dynamics::Vec4<double>(q[0], q[1], q[2], q[3]));
    for (int s = 0; s < 4; ++s) {
      d[s].setZero();
      for (int u = 0; u < 4; ++u) d[s] += q[u] * kSecond[s][u];
    }
    dd = &kSecond;
  }
  Eigen::Matrix3d R;
  std::array<Eigen::Matrix3d, 4> d;
  const std::array<std::array<Eigen::Matrix3d, 4>, 4>* dd;
};

// The assemblies' and propellers' terms of the body's angular acceleration
// (dynamics/aerial_model.h) but the servo reaction's I_a theta_ddot, from the rates w,
// thrusts F, tilts theta, motor commands u and tilt commands theta_cmd:
//   E = -J^-1 [w x (I_a (theta_1_dot + theta_2_dot) y_B + sum_i sigma_i I_p Omega_i t_i)
//              + sum_i sigma_i I_p (Omega_i_dot t_i + Omega_i theta_i_dot t_i')],
//   theta_i_dot = (theta_cmd_i - theta_i) / tau_s,  Omega_i = sqrt(F_i / k_F),
//   Omega_i_dot = (F_ss(u_i) - F_i) / (2 k_F Omega_i tau_m).
// y = (w, F, theta, u, theta_cmd): the 11 inputs it depends on.
constexpr int kSpinInputs = 11;
template <class T>
Eigen::Matrix<T, 3, 1> AssemblyRateTerms(const dynamics::AerialParams<double>& params, double voltage_v, const T* y) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const dynamics::AerialParams<T> p = params.Cast<T>();
  const Eigen::Matrix<T, 3, 1> w(y[0], y[1], y[2]);
  Eigen::Matrix<T, 3, 1> a(T(0), p.assembly_inertia_kg_m2 * ((y[9] - y[5]) + (y[10] - y[6])) / p.servo_time_constant_s,
                           T(0));
  Eigen::Matrix<T, 3, 1> b = Eigen::Matrix<T, 3, 1>::Zero();
  for (int i = 0; i < 2; ++i) {
    const T F = y[3 + i], th = y[5 + i];
    if (!(F > T(0))) continue;
    const T omega = sqrt(F / p.rotor.thrust_per_speed2_n_s2);
    const T spin = T(dynamics::SpinDirection(i)) * p.rotor.spin_inertia_kg_m2;
    const Eigen::Matrix<T, 3, 1> t(sin(th), T(0), cos(th)), t_prime(cos(th), T(0), -sin(th));
    const T F_ss = dynamics::SteadyThrust(p.rotor, y[7 + i], T(voltage_v));
    const T omega_dot = (F_ss - F) / (T(2) * p.rotor.thrust_per_speed2_n_s2 * p.rotor.time_constant_s * omega);
    const T tilt_rate = (y[9 + i] - th) / p.servo_time_constant_s;
    a += spin * omega * t;
    b += spin * (omega_dot * t + omega * tilt_rate * t_prime);
  }
  const Eigen::Matrix<T, 3, 1> total = w.cross(a) + b;
  return Eigen::Matrix<T, 3, 1>(-total[0] / p.inertia_kg_m2[0], -total[1] / p.inertia_kg_m2[1],
                                -total[2] / p.inertia_kg_m2[2]);
}

// The columns of z = [x; u] that AssemblyRateTerms' y takes.
constexpr std::array<int, kSpinInputs> kSpinColumns = {
    AerialIndex::kRate,         AerialIndex::kRate + 1,        AerialIndex::kRate + 2,
    AerialIndex::kThrust,       AerialIndex::kThrust + 1,      AerialIndex::kTilt,
    AerialIndex::kTilt + 1,     NX + AerialIndex::kMotorCommand, NX + AerialIndex::kMotorCommand + 1,
    NX + AerialIndex::kTiltCommand, NX + AerialIndex::kTiltCommand + 1};

// f(x, u) of the aerial model with the servo's rate clamp replaced by its unclamped,
// smooth law theta_dot = (theta_cmd - theta) / tau_s (the clamp is a separate
// constraint, ServoRate). The servo's reaction on the body, -I_a (theta_1_ddot +
// theta_2_ddot) / J_yy, is not in f: with the tilt commands moving between the knots its
// integral over an interval is exactly -I_a / J_yy times the change of theta_1_dot +
// theta_2_dot, linear in the knots, which MomentumTerm adds to the pitch-rate defect
// (the trapezoid rule applied to the angular momentum J_yy w_y + I_a sum theta_dot).
struct AerialModel {
  static constexpr int kStates = NX, kInputs = NU;
  // Nonlinear in attitude, rates, thrusts, tilts and the motor and tilt commands (thrust
  // curve, gyroscopic terms); linear with constant coefficients in position and velocity.
  static constexpr int kHessianVars = 15;
  std::array<int, kHessianVars> HessianVariables() const {
    return {AerialIndex::kQuaternion, AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2,
            AerialIndex::kQuaternion + 3, AerialIndex::kRate, AerialIndex::kRate + 1, AerialIndex::kRate + 2,
            AerialIndex::kThrust, AerialIndex::kThrust + 1, AerialIndex::kTilt, AerialIndex::kTilt + 1,
            NX + AerialIndex::kMotorCommand, NX + AerialIndex::kMotorCommand + 1,
            NX + AerialIndex::kTiltCommand, NX + AerialIndex::kTiltCommand + 1};
  }
  dynamics::AerialParams<double> params;
  double voltage_v;
  template <class T>
  Eigen::Matrix<T, NX, 1> operator()(const Eigen::Matrix<T, NX, 1>& x, const Eigen::Matrix<T, NU, 1>& u, int) const {
    const dynamics::AerialParams<T> p = params.Cast<T>();
    dynamics::Vec2<T> tilt_rate;
    for (int i = 0; i < 2; ++i) {
      tilt_rate[i] = (u[AerialIndex::kTiltCommand + i] - x[AerialIndex::kTilt + i]) / p.servo_time_constant_s;
    }
    return dynamics::AerialDerivativeWithTiltMotion<T>(p, x, u, T(voltage_v), tilt_rate, dynamics::Vec2<T>::Zero());
  }

  // C of the defects' C (z_{k+1} - z_k): + I_a / J_yy (theta_dot_{k+1} - theta_dot_k) on
  // the pitch rate, theta_dot = (theta_cmd - theta) / tau_s.
  Eigen::Matrix<double, NX, NX + NU> MomentumTerm() const {
    Eigen::Matrix<double, NX, NX + NU> C = Eigen::Matrix<double, NX, NX + NU>::Zero();
    const double c = params.assembly_inertia_kg_m2 / (params.inertia_kg_m2[1] * params.servo_time_constant_s);
    for (int i = 0; i < 2; ++i) {
      C(AerialIndex::kRate + 1, AerialIndex::kTilt + i) = -c;
      C(AerialIndex::kRate + 1, NX + AerialIndex::kTiltCommand + i) = c;
    }
    return C;
  }

  // f(z) and df/dz (z = [x; u]) in closed form, the equations of
  // dynamics::AerialDerivative differentiated by hand (ocp_jacobian_test checks them
  // against finite differences); a Jet<double, 21> pass costs about 5 % of the bench
  // flight's instructions:
  //   dp/dt = v;  dv/dt = (R(q) F_B - c_d v) / m - g:  d/dq_s dR/dq_s F_B / m,
  //     d/dF_i R t_i / m, d/dtheta_i F_i R t_i' / m;
  //   dq/dt = q (x) (0, w) / 2: bilinear;
  //   dw/dt = (sum_i F_i M_i t_i - w x J w) / J with M_i f = r_i x f + s_i c_d f;
  //   dF_i/dt = (SteadyThrust(u_i) - F_i) / tau_F;  dtheta_i/dt = (theta_cmd_i - theta_i) / tau_s.
  void Jacobian(const double* z, int, Eigen::Matrix<double, NX, 1>* f, Eigen::Matrix<double, NX, NX + NU>* J) const {
    using I = AerialIndex;
    *f = (*this)(Eigen::Matrix<double, NX, 1>(Eigen::Map<const Eigen::Matrix<double, NX, 1>>(z)),
                 Eigen::Matrix<double, NU, 1>(Eigen::Map<const Eigen::Matrix<double, NU, 1>>(z + NX)), 0);
    J->setZero();
    const double m = params.mass_kg;
    const Eigen::Vector3d& inertia = params.inertia_kg_m2;
    for (int i = 0; i < 3; ++i) {
      (*J)(I::kPosition + i, I::kVelocity + i) = 1;
      (*J)(I::kVelocity + i, I::kVelocity + i) = -params.linear_drag_n_s_m / m;
    }
    const RotationDerivatives rot(z + I::kQuaternion);
    Eigen::Vector3d force_B = Eigen::Vector3d::Zero();
    for (int i = 0; i < 2; ++i) {
      const double F = z[I::kThrust + i], th = z[I::kTilt + i];
      const Eigen::Vector3d t(std::sin(th), 0, std::cos(th)), tp(std::cos(th), 0, -std::sin(th));
      force_B += F * t;
      const Eigen::Vector3d r = dynamics::RotorPosition_B(params, i);
      const double spin = (i == 0 ? -1.0 : 1.0) * params.rotor.drag_torque_coeff_m;
      const Eigen::Vector3d torque_t = r.cross(t) + spin * t, torque_tp = r.cross(tp) + spin * tp;
      J->block<3, 1>(I::kVelocity, I::kThrust + i) = rot.R * t / m;
      J->block<3, 1>(I::kVelocity, I::kTilt + i) = F * rot.R * tp / m;
      J->block<3, 1>(I::kRate, I::kThrust + i) = torque_t.cwiseQuotient(inertia);
      J->block<3, 1>(I::kRate, I::kTilt + i) = (F * torque_tp).cwiseQuotient(inertia);
      (*J)(I::kThrust + i, I::kThrust + i) = -1 / params.rotor.time_constant_s;
      (*J)(I::kTilt + i, I::kTilt + i) = -1 / params.servo_time_constant_s;
      (*J)(I::kTilt + i, NX + I::kTiltCommand + i) = 1 / params.servo_time_constant_s;
      using J1 = ceres::Jet<double, 1>;
      const J1 thrust = dynamics::SteadyThrust(params.rotor.Cast<J1>(), J1(z[NX + I::kMotorCommand + i], 0), J1(voltage_v));
      (*J)(I::kThrust + i, NX + I::kMotorCommand + i) = thrust.v[0] / params.rotor.time_constant_s;
    }
    for (int s = 0; s < 4; ++s) J->block<3, 1>(I::kVelocity, I::kQuaternion + s) = rot.d[s] * force_B / m;
    const dynamics::Vec4<double> q = Eigen::Map<const Eigen::Vector4d>(z + I::kQuaternion);
    const dynamics::Vec4<double> w(0, z[I::kRate], z[I::kRate + 1], z[I::kRate + 2]);
    for (int s = 0; s < 4; ++s) {
      J->block<4, 1>(I::kQuaternion, I::kQuaternion + s) = 0.5 * dynamics::QuaternionProduct<double>(dynamics::Vec4<double>::Unit(s), w);
    }
    for (int j = 0; j < 3; ++j) {
      J->block<4, 1>(I::kQuaternion, I::kRate + j) = 0.5 * dynamics::QuaternionProduct<double>(q, dynamics::Vec4<double>::Unit(1 + j));
    }
    // d(w x J w)/dw, row by row: ((J_z - J_y) w_y w_z, (J_x - J_z) w_x w_z, (J_y - J_x) w_x w_y).
    const double wx = w[1], wy = w[2], wz = w[3];
    const double cx = inertia[2] - inertia[1], cy = inertia[0] - inertia[2], cz = inertia[1] - inertia[0];
    (*J)(I::kRate, I::kRate + 1) = -cx * wz / inertia[0];
    (*J)(I::kRate, I::kRate + 2) = -cx * wy / inertia[0];
    (*J)(I::kRate + 1, I::kRate) = -cy * wz / inertia[1];
    (*J)(I::kRate + 1, I::kRate + 2) = -cy * wx / inertia[1];
    (*J)(I::kRate + 2, I::kRate) = -cz * wy / inertia[2];
    (*J)(I::kRate + 2, I::kRate + 1) = -cz * wx / inertia[2];
    // The assemblies' and propellers' terms: one Jet over their 11 inputs.
    using JS = ceres::Jet<double, kSpinInputs>;
    JS y[kSpinInputs];
    for (int a = 0; a < kSpinInputs; ++a) y[a] = JS(z[kSpinColumns[a]], a);
    const Eigen::Matrix<JS, 3, 1> extra = AssemblyRateTerms(params, voltage_v, y);
    for (int r = 0; r < 3; ++r) {
      for (int a = 0; a < kSpinInputs; ++a) (*J)(I::kRate + r, kSpinColumns[a]) += extra[r].v[a];
    }
  }

  // sum_i mu_i d2 f_i / dz_s dz_t over HessianVariables() (H, K x K, both triangles),
  // in closed form term by term (the same equations as dynamics::AerialDerivative):
  //   velocity and rate rows  phi = sum_i F_i gamma_i,  gamma_i = (R(q)^T a + m_i) . t(theta_i)
  //     with a = mu_v / m, b = mu_w / J (elementwise), m_i = b x r_i + s_i c_d b (the rotor
  //     torque r_i x f + s_i c_d f dotted with b), t(theta) = (sin theta, 0, cos theta):
  //     d2/dF_i dtheta_i = gamma_i', d2/dtheta_i^2 = -F_i gamma_i,
  //     d2/dF_i dq = dR/dq t_i . a, d2/dtheta_i dq = F_i dR/dq t_i' . a,
  //     d2/dq2 = a^T d2R/dq2 F_B (R(q) is quadratic in q: its derivatives from one Jet2<4>);
  //   gyroscopic term -b . (w x J w): constant, bilinear in pairs of rates;
  //   quaternion rows mu_q . q (x) (0, w) / 2: constant, bilinear in (q, w);
  //   thrust rows mu_F / tau_F d2 SteadyThrust / du2 (a Jet2<1> per rotor).
  // Written out because nested Jets over (q, F, theta) and (q, w) cost 302 M of the bench
  // flight's 1 822 M instructions; ocp_jacobian_test checks this against finite differences.
  void WeightedHessian(const double* z, int, const double* mu, Eigen::Matrix<double, kHessianVars, kHessianVars>* H) const {
    using I = AerialIndex;
    H->setZero();
    // Positions of the inputs in HessianVariables(): q 0-3, w 4-6, F 7-8, theta 9-10, u 11-12,
    // theta_cmd 13-14.
    auto sym = [H](int r, int c, double v) {
      (*H)(r, c) += v;
      if (r != c) (*H)(c, r) += v;
    };
    const RotationDerivatives rot(z + I::kQuaternion);
    const Eigen::Vector3d a = Eigen::Map<const Eigen::Vector3d>(mu + I::kVelocity) / params.mass_kg;
    const Eigen::Vector3d b = Eigen::Map<const Eigen::Vector3d>(mu + I::kRate).cwiseQuotient(params.inertia_kg_m2);
    const Eigen::Vector3d g = rot.R.transpose() * a;
    Eigen::Vector3d force_B = Eigen::Vector3d::Zero();
    for (int i = 0; i < 2; ++i) {
      const double F = z[I::kThrust + i], th = z[I::kTilt + i];
      const Eigen::Vector3d t(std::sin(th), 0, std::cos(th)), tp(std::cos(th), 0, -std::sin(th));
      const Eigen::Vector3d m = b.cross(dynamics::RotorPosition_B(params, i)) +
                                (i == 0 ? -1.0 : 1.0) * params.rotor.drag_torque_coeff_m * b;
      const double gamma = (g + m).dot(t), gamma_p = (g + m).dot(tp);
      sym(7 + i, 9 + i, gamma_p);
      sym(9 + i, 9 + i, -F * gamma);
      for (int s = 0; s < 4; ++s) {
        const Eigen::Vector3d dg = rot.d[s].transpose() * a;
        sym(7 + i, s, dg.dot(t));
        sym(9 + i, s, F * dg.dot(tp));
      }
      force_B += F * t;
    }
    for (int s = 0; s < 4; ++s) {
      for (int u = 0; u <= s; ++u) sym(s, u, a.dot((*rot.dd)[s][u] * force_B));
    }
    const Eigen::Vector3d& J = params.inertia_kg_m2;
    sym(5, 6, -b[0] * (J[2] - J[1]));
    sym(4, 6, -b[1] * (J[0] - J[2]));
    sym(4, 5, -b[2] * (J[1] - J[0]));
    const dynamics::Vec4<double> mu_q = Eigen::Map<const Eigen::Vector4d>(mu + I::kQuaternion);
    for (int s = 0; s < 4; ++s) {
      for (int j = 0; j < 3; ++j) {
        dynamics::Vec4<double> e_q = dynamics::Vec4<double>::Zero(), e_w = dynamics::Vec4<double>::Zero();
        e_q[s] = 1;
        e_w[1 + j] = 1;
        sym(s, 4 + j, 0.5 * mu_q.dot(dynamics::QuaternionProduct<double>(e_q, e_w)));
      }
    }
    for (int i = 0; i < 2; ++i) {
      using J1 = internal::Jet2<1>;
      const std::array<int, 1> vars = {NX + I::kMotorCommand + i};
      J1 zz[NX + NU];
      internal::SeedSecondOrder<1, NX + NU>(z, vars, zz);
      const J1 thrust = dynamics::SteadyThrust(params.rotor.Cast<J1>(), zz[NX + I::kMotorCommand + i], J1(voltage_v));
      (*H)(11 + i, 11 + i) += mu[I::kThrust + i] / params.rotor.time_constant_s * thrust.v[0].v[0];
    }
    // The assemblies' and propellers' terms, weighted by the rate rows' multipliers:
    // one Jet2 pass over their 11 inputs (w, F, theta, u, theta_cmd at positions 4-14).
    using J11 = internal::Jet2<kSpinInputs>;
    J11 y[kSpinInputs];
    for (int a = 0; a < kSpinInputs; ++a) {
      y[a] = J11(internal::InnerJet<kSpinInputs>(ceres::Jet<double, kSpinInputs>(z[kSpinColumns[a]], a)), a);
    }
    const Eigen::Matrix<J11, 3, 1> extra = AssemblyRateTerms(params, voltage_v, y);
    for (int a = 0; a < kSpinInputs; ++a) {
      for (int b = 0; b < kSpinInputs; ++b) {
        double v = 0;
        for (int r = 0; r < 3; ++r) v += mu[I::kRate + r] * extra[r].v[a].v[b];
        (*H)(4 + a, 4 + b) += v;
      }
    }
  }
};

// The rotor drag's share of the velocity and rate rows of f (dynamics/aerial_model.h):
//   dv/dt += R(q) F_rd / m,  dw/dt += tau_rd / J  (elementwise),
// F_rd, tau_rd = dynamics::RotorDragWrench_B at v_B = R(q)^T v, from
// y = (v, q, F, theta): the 11 inputs it depends on. Rows 0-2 velocity, 3-5 rate.
constexpr int kRotorDragInputs = 11;
template <class T>
Eigen::Matrix<T, 6, 1> RotorDragRateTerms(const dynamics::AerialParams<double>& params, const T* y) {
  const dynamics::AerialParams<T> p = params.Cast<T>();
  const dynamics::Vec3<T> v_W(y[0], y[1], y[2]);
  const dynamics::Mat3<T> R = dynamics::RotationFromQuaternion(dynamics::Vec4<T>(y[3], y[4], y[5], y[6]));
  dynamics::Vec3<T> force_B, torque_B;
  dynamics::RotorDragWrench_B(p, dynamics::Vec2<T>(y[7], y[8]), dynamics::Vec2<T>(y[9], y[10]),
                              dynamics::Vec3<T>(R.transpose() * v_W), &force_B, &torque_B);
  Eigen::Matrix<T, 6, 1> out;
  out.template head<3>() = R * force_B / p.mass_kg;
  out.template tail<3>() = torque_B.cwiseQuotient(p.inertia_kg_m2);
  return out;
}

// The columns of z = [x; u] that RotorDragRateTerms' y takes, and their positions in
// AerialModelWithRotorDrag::HessianVariables().
constexpr std::array<int, kRotorDragInputs> kRotorDragColumns = {
    AerialIndex::kVelocity,       AerialIndex::kVelocity + 1,   AerialIndex::kVelocity + 2,
    AerialIndex::kQuaternion,     AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2,
    AerialIndex::kQuaternion + 3, AerialIndex::kThrust,         AerialIndex::kThrust + 1,
    AerialIndex::kTilt,           AerialIndex::kTilt + 1};
constexpr std::array<int, kRotorDragInputs> kRotorDragHessianPositions = {15, 16, 17, 0, 1, 2, 3, 7, 8, 9, 10};

// AerialModel with the rotor drag (used when the robot file has it, so that a robot
// without it keeps AerialModel's Hessian pattern): f is the same dynamics function, which
// then holds the rotor drag; the drag makes the velocity rows nonlinear in (v, q, F,
// theta), so the velocity joins the Hessian's variables (positions 15-17), and its share
// of df/dz and of sum_i mu_i d2 f_i is one Jet (Jet2) pass over its 11 inputs, added to
// AerialModel's closed forms (ocp_jacobian_test checks both against finite differences).
struct AerialModelWithRotorDrag : AerialModel {
  static constexpr int kHessianVars = AerialModel::kHessianVars + 3;
  std::array<int, kHessianVars> HessianVariables() const {
    const auto base = AerialModel::HessianVariables();
    std::array<int, kHessianVars> vars;
    std::copy(base.begin(), base.end(), vars.begin());
    for (int i = 0; i < 3; ++i) vars[AerialModel::kHessianVars + i] = AerialIndex::kVelocity + i;
    return vars;
  }
  void Jacobian(const double* z, int k, Eigen::Matrix<double, NX, 1>* f, Eigen::Matrix<double, NX, NX + NU>* J) const {
    AerialModel::Jacobian(z, k, f, J);
    using JD = ceres::Jet<double, kRotorDragInputs>;
    JD y[kRotorDragInputs];
    for (int a = 0; a < kRotorDragInputs; ++a) y[a] = JD(z[kRotorDragColumns[a]], a);
    const Eigen::Matrix<JD, 6, 1> drag = RotorDragRateTerms(params, y);
    for (int r = 0; r < 6; ++r) {
      const int row = r < 3 ? AerialIndex::kVelocity + r : AerialIndex::kRate + r - 3;
      for (int a = 0; a < kRotorDragInputs; ++a) (*J)(row, kRotorDragColumns[a]) += drag[r].v[a];
    }
  }
  void WeightedHessian(const double* z, int k, const double* mu,
                       Eigen::Matrix<double, kHessianVars, kHessianVars>* H) const {
    Eigen::Matrix<double, AerialModel::kHessianVars, AerialModel::kHessianVars> base;
    AerialModel::WeightedHessian(z, k, mu, &base);
    H->setZero();
    H->topLeftCorner<AerialModel::kHessianVars, AerialModel::kHessianVars>() = base;
    using JD2 = internal::Jet2<kRotorDragInputs>;
    JD2 y[kRotorDragInputs];
    for (int a = 0; a < kRotorDragInputs; ++a) {
      y[a] = JD2(internal::InnerJet<kRotorDragInputs>(ceres::Jet<double, kRotorDragInputs>(z[kRotorDragColumns[a]], a)), a);
    }
    const Eigen::Matrix<JD2, 6, 1> drag = RotorDragRateTerms(params, y);
    for (int a = 0; a < kRotorDragInputs; ++a) {
      for (int b = 0; b < kRotorDragInputs; ++b) {
        double v = 0;
        for (int r = 0; r < 3; ++r) {
          v += mu[AerialIndex::kVelocity + r] * drag[r].v[a].v[b] + mu[AerialIndex::kRate + r] * drag[3 + r].v[a].v[b];
        }
        (*H)(kRotorDragHessianPositions[a], kRotorDragHessianPositions[b]) += v;
      }
    }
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

// Tilt of z_B from vertical within the limit, for the attitude the quaternion stands for
// whatever its norm (the knots' q drift from unit length by up to 1 %, and the setpoint
// stream normalises): cos(tilt) = (w^2 + z^2 - x^2 - y^2) / |q|^2 >= c, i.e.
// (1 - c)(w^2 + z^2) - (1 + c)(x^2 + y^2) >= 0 (bounding 1 - 2(x^2 + y^2) instead let
// the stream reach 30.09 degrees against 30). c is the cosine of the limit minus
// kTiltKnotMarginRad: between knots the stream's normalised linear interpolation follows
// the geodesic, whose tilt can bulge past the knots' (docs/ocp.md, tests).
constexpr double kTiltKnotMarginRad = 0.25 * M_PI / 180;

struct AttitudeTilt {
  static constexpr int kRows = 1;
  static constexpr int kHessianVars = 4;
  std::array<int, 4> HessianVariables() const {
    return {AerialIndex::kQuaternion, AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2,
            AerialIndex::kQuaternion + 3};
  }
  double cos_limit;
  std::vector<int> Depends() const {
    return {AerialIndex::kQuaternion, AerialIndex::kQuaternion + 1, AerialIndex::kQuaternion + 2,
            AerialIndex::kQuaternion + 3};
  }
  template <class T>
  void operator()(const T* z, int, T* out) const {
    const T* q = z + AerialIndex::kQuaternion;
    out[0] = T(1 - cos_limit) * (q[0] * q[0] + q[3] * q[3]) - T(1 + cos_limit) * (q[1] * q[1] + q[2] * q[2]);
  }
  void Bounds(int, int, double* lo, double* hi) const {
    *lo = 0;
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
  // d2 P / dz2 over HessianVariables() (H, both triangles) by the chain rule through each
  // rotor's two arguments, P = sum_i g(F_i, a_i) with the axial inflow
  // a_i = t(theta_i) . R(q)^T v = v^T R(q) t(theta_i) (as dynamics::AerialRotorPower):
  //   H = g_a d2a + g_aa da da^T + g_Fa (e_F da^T + da e_F^T) + g_FF e_F e_F^T,
  // a_i in closed form over (v, q, theta_i) (da/dv = R t, da/dq = v^T dR/dq t,
  // da/dtheta = v^T R t'; d2a: v-q dR/dq t, v-theta R t', q-q v^T d2R/dq2 t,
  // q-theta v^T dR/dq t', theta-theta -a), g over (F, a) with Jet2<2>
  // (ocp_jacobian_test checks it against finite differences).
  void PowerHessian(const double* z, int, Eigen::Matrix<double, kHessianVars, kHessianVars>* H) const {
    using I = AerialIndex;
    H->setZero();
    const RotationDerivatives rot(z + I::kQuaternion);
    const Eigen::Vector3d v = Eigen::Map<const Eigen::Vector3d>(z + I::kVelocity);
    for (int i = 0; i < 2; ++i) {
      // Positions in HessianVariables(): v 0-2, q 3-6, F 7-8, theta 9-10.
      const std::array<int, 8> local = {0, 1, 2, 3, 4, 5, 6, 9 + i};
      const int f_local = 7 + i;
      const double th = z[I::kTilt + i];
      const Eigen::Vector3d t(std::sin(th), 0, std::cos(th)), tp(std::cos(th), 0, -std::sin(th));
      const Eigen::Vector3d Rt = rot.R * t, Rtp = rot.R * tp;
      Eigen::Matrix<double, 8, 1> da;
      Eigen::Matrix<double, 8, 8> d2a = Eigen::Matrix<double, 8, 8>::Zero();
      da.head<3>() = Rt;
      for (int s = 0; s < 4; ++s) {
        const Eigen::Vector3d dRt = rot.d[s] * t;
        da[3 + s] = v.dot(dRt);
        for (int j = 0; j < 3; ++j) d2a(j, 3 + s) = d2a(3 + s, j) = dRt[j];
        d2a(3 + s, 7) = d2a(7, 3 + s) = v.dot(rot.d[s] * tp);
        for (int u = 0; u < 4; ++u) d2a(3 + s, 3 + u) = v.dot((*rot.dd)[s][u] * t);
      }
      const double a = v.dot(Rt);
      da[7] = v.dot(Rtp);
      for (int j = 0; j < 3; ++j) d2a(j, 7) = d2a(7, j) = Rtp[j];
      d2a(7, 7) = -a;
      using G = internal::Jet2<2>;
      const std::array<int, 2> gvars = {0, 1};
      const double fa[2] = {z[I::kThrust + i], a};
      G ga[2];
      internal::SeedSecondOrder<2, 2>(fa, gvars, ga);
      const G g = dynamics::RotorElectricalPower<G>(params.rotor.Cast<G>(), ga[0], ga[1]);
      const double g_a = g.a.v[1], g_ff = g.v[0].v[0], g_fa = g.v[0].v[1], g_aa = g.v[1].v[1];
      for (int s = 0; s < 8; ++s) {
        for (int t2 = 0; t2 < 8; ++t2) (*H)(local[s], local[t2]) += g_a * d2a(s, t2) + g_aa * da[s] * da[t2];
        (*H)(local[s], f_local) += g_fa * da[s];
        (*H)(f_local, local[s]) += g_fa * da[s];
      }
      (*H)(f_local, f_local) += g_ff;
    }
  }
};

// Knot k's state bounds: the path limits, the start fixed, the end's boundary conditions.
void FlightStateBounds(const OcpParams& p, const FlightSpec& spec, const OcpSettings& s, int k, int N,
                       Eigen::Matrix<double, NX, 1>* lo, Eigen::Matrix<double, NX, 1>* hi) {
  using I = AerialIndex;
  lo->setConstant(-1e4);
  hi->setConstant(1e4);
  for (int i = 0; i < 2; ++i) {
    (*lo)[I::kVelocity + i] = -s.max_air_speed_mps;
    (*hi)[I::kVelocity + i] = s.max_air_speed_mps;
  }
  (*lo)[I::kVelocity + 2] = -spec.max_descent_mps.value_or(s.max_climb_mps);
  (*hi)[I::kVelocity + 2] = spec.max_ascent_mps.value_or(s.max_climb_mps);
  lo->segment<4>(I::kQuaternion).setConstant(-1.2);
  hi->segment<4>(I::kQuaternion).setConstant(1.2);
  lo->segment<3>(I::kRate).setConstant(-p.max_body_rate_rad_s);
  hi->segment<3>(I::kRate).setConstant(p.max_body_rate_rad_s);
  lo->segment<2>(I::kThrust).setConstant(p.aerial.rotor.min_thrust_n);
  hi->segment<2>(I::kThrust).setConstant(p.aerial.rotor.max_thrust_n);
  lo->segment<2>(I::kTilt).setConstant(-p.tilt_limit_rad);
  hi->segment<2>(I::kTilt).setConstant(p.tilt_limit_rad);
  if (k == 0) *lo = *hi = spec.start;
  if (k < N) return;
  lo->segment<3>(I::kPosition) = hi->segment<3>(I::kPosition) = spec.waypoints.back();
  lo->segment<2>(I::kVelocity).setZero();
  hi->segment<2>(I::kVelocity).setZero();
  (*lo)[I::kVelocity + 2] = spec.end_vz_min_mps;
  (*hi)[I::kVelocity + 2] = spec.end_vz_max_mps;
  lo->segment<3>(I::kRate).setZero();
  hi->segment<3>(I::kRate).setZero();
  if (spec.end_level) {
    lo->segment<2>(I::kQuaternion + 1).setZero();
    hi->segment<2>(I::kQuaternion + 1).setZero();
  }
}

// The states and inputs with their bounds and the warm start: along the polyline with a
// smooth rest-to-rest profile, hovering at the start's heading; the start state first,
// the end at the last waypoint with the end window's mean climb rate.
std::pair<VariableSet, VariableSet> FlightVariables(const OcpParams& p, const FlightSpec& spec, const OcpSettings& s) {
  using I = AerialIndex;
  const int knots = spec.knots, N = knots - 1;
  const double hover = p.aerial.mass_kg * p.aerial.gravity_mps2 / 2;
  const double hover_cmd = dynamics::CommandForThrust(p.aerial.rotor, hover, p.nominal_voltage_v);
  const PolylinePath path(spec.waypoints);
  const double yaw = dynamics::YawPitchRollFromQuaternion(spec.start.segment<4>(I::kQuaternion))[0];
  VariableSet X = internal::SizedVariables("aerial states", knots * NX);
  VariableSet U = internal::SizedVariables("aerial inputs", knots * NU);
  for (int k = 0; k < knots; ++k) {
    const internal::RestToRest r = internal::RestToRestAt(k, N, spec.nominal_duration_s);
    dynamics::AerialState<double> x = dynamics::AerialState<double>::Zero();
    x.segment<3>(I::kPosition) = path.At(r.sigma * path.length());
    x.segment<3>(I::kVelocity) = path.Direction(r.sigma * path.length()) * r.sigma_dot * path.length();
    x.segment<4>(I::kQuaternion) = dynamics::QuaternionFromYawPitchRoll(yaw, 0, 0);
    x.segment<2>(I::kThrust).setConstant(hover);
    if (k == 0) x = spec.start;
    if (k == N) {
      x.segment<3>(I::kPosition) = spec.waypoints.back();
      x.segment<3>(I::kVelocity) = Eigen::Vector3d(0, 0, 0.5 * (spec.end_vz_min_mps + spec.end_vz_max_mps));
    }
    X.initial.segment<NX>(k * NX) = x;
    U.initial.segment<NU>(k * NU) << hover_cmd, hover_cmd, 0, 0;
    Eigen::Matrix<double, NX, 1> lo, hi;
    FlightStateBounds(p, spec, s, k, N, &lo, &hi);
    X.lower.segment<NX>(k * NX) = lo;
    X.upper.segment<NX>(k * NX) = hi;
    U.lower.segment<NU>(k * NU) << 0, 0, -p.tilt_limit_rad, -p.tilt_limit_rad;
    U.upper.segment<NU>(k * NU) << 1, 1, p.tilt_limit_rad, p.tilt_limit_rad;
  }
  return {std::move(X), std::move(U)};
}

// The clearance required at each knot: the parameter, or what the plan itself had where
// it starts on the ground (the warm start's distance minus 2 cm).
std::vector<double> RequiredClearance(const Eigen::VectorXd& X0, const FlightSpec& spec, const OcpParams& p,
                                      const Obstacles& obstacles) {
  std::vector<double> clearance(spec.knots);
  Eigen::Vector3d grad;
  for (int k = 0; k < spec.knots; ++k) {
    clearance[k] = p.clearance_m;
    if (spec.clearance_from_plan) {
      clearance[k] = std::min(p.clearance_m, obstacles.Distance(X0.segment<3>(k * NX), &grad) - 0.02);
    }
  }
  return clearance;
}

void AddFlightConstraints(const OcpParams& p, const OcpSettings& s, const Obstacles& obstacles, const Vars& v,
                          const std::vector<double>& clearance, Problem* problem) {
  const int N = v.intervals;
  if (dynamics::HasRotorDrag(p.aerial)) {
    problem->AddConstraints(std::make_unique<internal::TrapezoidDefects<AerialModelWithRotorDrag>>(
        AerialModelWithRotorDrag{{p.aerial, p.nominal_voltage_v}}, v, StateNames()));
  } else {
    problem->AddConstraints(std::make_unique<internal::TrapezoidDefects<AerialModel>>(
        AerialModel{p.aerial, p.nominal_voltage_v}, v, StateNames()));
  }
  problem->AddConstraints(std::make_unique<internal::KnotConstraints<ServoRate, NX, NU>>(
      "servo rate", ServoRate{p.aerial.servo_time_constant_s, p.aerial.servo_rate_limit_rad_s}, v, 0, N));
  problem->AddConstraints(std::make_unique<internal::KnotConstraints<AttitudeTilt, NX, NU>>(
      "attitude", AttitudeTilt{std::cos(p.max_attitude_tilt_rad - kTiltKnotMarginRad)}, v, 1, N));
  problem->AddConstraints(std::make_unique<internal::KnotConstraints<SpeedSquared, NX, NU>>(
      "speed", SpeedSquared{s.max_air_speed_mps}, v, 1, N - 1));
  if (!obstacles.empty()) {
    // The chord rows' c (chord_clearance.h): each knot's, then each interval's the
    // smaller of its two knots'.
    std::vector<double> rows = clearance;
    for (int k = 0; k < v.intervals; ++k) rows.push_back(std::min(clearance[k], clearance[k + 1]));
    problem->AddConstraints(std::make_unique<internal::ChordClearance<3, NX, NU, AerialIndex::kPosition>>(
        obstacles, v, 0, v.intervals, std::move(rows)));
  }
}

void AddFlightCosts(const OcpParams& p, const OcpSettings& s, const Vars& v, Problem* problem) {
  problem->AddCost(std::make_unique<internal::IntegratedPower<RotorPower, NX, NU>>(RotorPower{p.aerial, p.power.IdlePower()}, v));
  if (s.time_weight_j_per_s > 0) problem->AddCost(std::make_unique<internal::TimeCost>(v.duration, s.time_weight_j_per_s));
  Eigen::VectorXd w(NU);
  w << s.motor_rate_weight_j, s.motor_rate_weight_j, s.tilt_rate_weight_j_per_rad2, s.tilt_rate_weight_j_per_rad2;
  problem->AddCost(std::make_unique<internal::InputRateCost>(v.u, NU, w));
}

}  // namespace

FlightProblem::FlightProblem(const OcpParams& p, const FlightSpec& spec, const OcpSettings& s,
                             const Obstacles& obstacles)
    : knots_(spec.knots) {
  internal::CheckSegmentSpec("flight", spec.waypoints.size(), knots_, spec.nominal_duration_s);
  auto [X, U] = FlightVariables(p, spec, s);
  clearance_ = RequiredClearance(X.initial, spec, p, obstacles);
  x_ = problem_.AddVariables(std::move(X));
  u_ = problem_.AddVariables(std::move(U));
  duration_ = problem_.AddVariables(internal::DurationVariable(spec.nominal_duration_s));
  const Vars v{x_, u_, duration_, knots_ - 1};
  AddFlightConstraints(p, s, obstacles, v, clearance_, &problem_);
  AddFlightCosts(p, s, v, &problem_);
}

FlightKnots FlightProblem::Decode(const Eigen::VectorXd& z) const {
  FlightKnots out;
  internal::DecodeKnots(problem_.layout(), Vars{x_, u_, duration_, knots_ - 1}, z, &out);
  return out;
}

double FlightEnergy(const OcpParams& p, const FlightKnots& knots) {
  return internal::TrapezoidEnergy(knots, [&](const auto& x, const auto&) {
    return dynamics::AerialElectricalPower(p.aerial, p.power, x);
  });
}

}  // namespace capsule::ocp
