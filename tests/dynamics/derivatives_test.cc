// Every model function differentiated by automatic differentiation (Ceres Jets over the
// templated models, as the optimizer and the identification use them) against central
// finite differences, at random states away from the saturation kinks.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/power.h"
#include "capsule/dynamics/wheel_ground_forces.h"
#include "capsule/dynamics/wheel_model.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"

namespace capsule::dynamics {
namespace {

constexpr int kMaxInputs = 24;
using Jet = ceres::Jet<double, kMaxInputs>;
using VecX = Eigen::VectorXd;

// A model function z -> y, written once for double and once for Jets.
struct DifferentiableFunction {
  std::string name;
  int inputs;
  std::function<VecX(const VecX&)> value;
  std::function<Eigen::Matrix<Jet, Eigen::Dynamic, 1>(const Eigen::Matrix<Jet, Eigen::Dynamic, 1>&)> jet;
  std::function<VecX(std::mt19937&)> sample;
};

const robot::Robot& Robot() { return test_support::DefaultRobot(); }

template <class T>
void UnpackAerial(const Eigen::Matrix<T, Eigen::Dynamic, 1>& z, AerialState<T>* x, AerialInput<T>* u, T* v) {
  *x = z.template head<AerialIndex::kStateSize>();
  *u = z.template segment<AerialIndex::kInputSize>(AerialIndex::kStateSize);
  *v = z[AerialIndex::kStateSize + AerialIndex::kInputSize];
}

template <class T>
void UnpackWheel(const Eigen::Matrix<T, Eigen::Dynamic, 1>& z, WheelState<T>* x, WheelInput<T>* u,
                 WheelEnvironment<T>* env) {
  *x = z.template head<WheelIndex::kStateSize>();
  *u = z.template segment<WheelIndex::kInputSize>(WheelIndex::kStateSize);
  env->slope_rad = z[11];
  env->thrust_n = z.template segment<2>(12);
}

VecX SampleAerial(std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-1, 1);
  VecX z(AerialIndex::kStateSize + AerialIndex::kInputSize + 1);
  for (int i = 0; i < z.size(); ++i) z[i] = d(rng);
  Vec4<double> q = z.segment<4>(AerialIndex::kQuaternion);
  z.segment<4>(AerialIndex::kQuaternion) = q.normalized();
  z.segment<2>(AerialIndex::kThrust) = Vec2<double>(8 + 3 * d(rng), 8 + 3 * d(rng));
  z.segment<2>(AerialIndex::kTilt) *= 0.3;
  z.segment<2>(AerialIndex::kStateSize) = Vec2<double>(0.5 + 0.3 * d(rng), 0.5 + 0.3 * d(rng));
  // Tilt commands close to the tilts, so the servo stays inside its rate limit.
  for (int i = 0; i < 2; ++i) z[AerialIndex::kStateSize + 2 + i] = z[AerialIndex::kTilt + i] + 0.05 * d(rng);
  z[z.size() - 1] = 22 + d(rng);
  return z;
}

VecX SampleWheel(std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-1, 1);
  VecX z(14);
  for (int i = 0; i < 9; ++i) z[i] = d(rng);
  z[WheelIndex::kSpeed] = 0.5 + 0.3 * d(rng);  // away from the tanh's steep part at 0
  z[WheelIndex::kPitch] *= 0.3;
  // Wheel commands near the current relative speed, so the servo torque is not clamped.
  const WheelParams<double> p = WheelParamsFromRobot(Robot());
  const WheelState<double> x = z.head<9>();
  const Vec2<double> rel = ServoRelativeSpeed(p, x);
  z[9] = rel[0] + 0.3 * d(rng);
  z[10] = rel[1] + 0.3 * d(rng);
  z[11] = 0.15 * d(rng);
  z[12] = 2 + d(rng);
  z[13] = 2 + d(rng);
  return z;
}

template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1>;

// The default robot's model parameters in double and in Jets; Get<T>() picks T's.
struct ModelParams {
  AerialParams<double> aerial = AerialParamsFromRobot(Robot());
  WheelParams<double> wheel = WheelParamsFromRobot(Robot());
  PowerParams<double> power = PowerParamsFromRobot(Robot());
  AerialParams<Jet> aerial_jet = aerial.Cast<Jet>();
  WheelParams<Jet> wheel_jet = wheel.Cast<Jet>();
  PowerParams<Jet> power_jet{Jet(power.avionics_w), Jet(power.servo_idle_w), Jet(power.servo_torque_constant_n_m_per_a),
                             Jet(power.servo_resistance_ohm), Jet(power.servo_gear_efficiency)};

  template <class T>
  const AerialParams<T>& Aerial() const {
    if constexpr (std::is_same_v<T, double>) return aerial; else return aerial_jet;
  }
  template <class T>
  const WheelParams<T>& Wheel() const {
    if constexpr (std::is_same_v<T, double>) return wheel; else return wheel_jet;
  }
  template <class T>
  const PowerParams<T>& Power() const {
    if constexpr (std::is_same_v<T, double>) return power; else return power_jet;
  }
};

// f(z), a model function written once for any scalar (a generic lambda returning
// VecT<T> for a VecT<T> z), as the double and the Jet function of the test.
template <class F>
DifferentiableFunction Differentiable(const std::string& name, int inputs, F f,
                                      std::function<VecX(std::mt19937&)> sample) {
  return {name, inputs, [f](const VecX& z) { return f(z); }, [f](const VecT<Jet>& z) { return f(z); },
          std::move(sample)};
}

// g(params, x, u, v) of the aerial model, z = (x, u, battery voltage v).
template <class G>
DifferentiableFunction AerialFunction(const std::string& name, const ModelParams& m, G g) {
  const int inputs = AerialIndex::kStateSize + AerialIndex::kInputSize + 1;
  return Differentiable(name, inputs, [m, g](const auto& z) {
    using T = typename std::decay_t<decltype(z)>::Scalar;
    AerialState<T> x;
    AerialInput<T> u;
    T v;
    UnpackAerial(z, &x, &u, &v);
    return VecT<T>(g(m.Aerial<T>(), m.Power<T>(), x, u, v));
  }, SampleAerial);
}

// g(params, x, u, environment) of the wheel model, z = (x, u, slope, thrusts).
template <class G>
DifferentiableFunction WheelFunction(const std::string& name, const ModelParams& m, G g) {
  return Differentiable(name, 14, [m, g](const auto& z) {
    using T = typename std::decay_t<decltype(z)>::Scalar;
    WheelState<T> x;
    WheelInput<T> u;
    WheelEnvironment<T> e;
    UnpackWheel(z, &x, &u, &e);
    return VecT<T>(g(m.Wheel<T>(), m.Power<T>(), x, u, e));
  }, SampleWheel);
}

// A scalar as a 1-vector.
template <class T>
VecT<T> One(const T& y) {
  return VecT<T>::Constant(1, y);
}

// The default robot with rotor drag (about the size a fit of a rotor this class gives).
ModelParams WithRotorDrag() {
  ModelParams m;
  m.aerial.rotor_drag_n_s_m = 0.2;
  m.aerial.rotor_drag_moment_n_s = 0.01;
  m.aerial_jet = m.aerial.Cast<Jet>();
  return m;
}

std::vector<DifferentiableFunction> AllModelFunctions() {
  const ModelParams m;
  const ModelParams drag = WithRotorDrag();
  std::vector<DifferentiableFunction> fns;
  fns.push_back(AerialFunction("AerialDerivative with rotor drag", drag,
                               [](const auto& ap, const auto&, const auto& x, const auto& u, const auto& v) {
                                 return AerialDerivative(ap, x, u, v);
                               }));
  fns.push_back(AerialFunction("AerialSpecificForce_B with rotor drag", drag,
                               [](const auto& ap, const auto&, const auto& x, const auto&, const auto&) {
                                 return AerialSpecificForce_B(ap, x);
                               }));
  fns.push_back(AerialFunction("AerialDerivative", m, [](const auto& ap, const auto&, const auto& x, const auto& u,
                                                         const auto& v) { return AerialDerivative(ap, x, u, v); }));
  fns.push_back(AerialFunction("AerialSpecificForce_B", m,
                               [](const auto& ap, const auto&, const auto& x, const auto&, const auto&) {
                                 return AerialSpecificForce_B(ap, x);
                               }));
  fns.push_back(AerialFunction("AerialElectricalPower", m,
                               [](const auto& ap, const auto& pp, const auto& x, const auto&, const auto&) {
                                 return One(AerialElectricalPower(ap, pp, x));
                               }));
  fns.push_back(WheelFunction("WheelDerivative", m, [](const auto& wp, const auto&, const auto& x, const auto& u,
                                                       const auto& e) { return WheelDerivative(wp, x, u, e); }));
  fns.push_back(WheelFunction("GroundForces", m, [](const auto& wp, const auto&, const auto& x, const auto& u,
                                                    const auto& e) {
    const auto f = GroundForces(wp, x, u, e);
    using T = typename std::decay_t<decltype(x)>::Scalar;
    VecT<T> y(6);
    y << f.normal_n, f.traction_n, f.lateral_n;
    return y;
  }));
  fns.push_back(WheelFunction("WheelElectricalPower", m,
                              [](const auto& wp, const auto& pp, const auto& x, const auto& u, const auto&) {
                                return One(WheelElectricalPower(wp, pp, x, u));
                              }));
  return fns;
}

TEST(Derivatives, EveryModelFunctionMatchesFiniteDifferences) {
  std::mt19937 rng(42);
  for (const auto& fn : AllModelFunctions()) {
    ASSERT_LE(fn.inputs, kMaxInputs);
    for (int trial = 0; trial < 20; ++trial) {
      const VecX z = fn.sample(rng);
      Eigen::Matrix<Jet, Eigen::Dynamic, 1> zj(z.size());
      for (int i = 0; i < z.size(); ++i) zj[i] = Jet(z[i], i);
      const auto yj = fn.jet(zj);
      const VecX y = fn.value(z);
      for (int i = 0; i < z.size(); ++i) {
        const double h = 1e-6 * std::max(1.0, std::abs(z[i]));
        VecX zp = z, zm = z;
        zp[i] += h;
        zm[i] -= h;
        const VecX fd = (fn.value(zp) - fn.value(zm)) / (2 * h);
        for (int k = 0; k < y.size(); ++k) {
          ASSERT_NEAR(yj[k].a, y[k], 1e-12 * std::max(1.0, std::abs(y[k])));
          const double ad = yj[k].v[i];
          ASSERT_NEAR(ad, fd[k], 1e-5 * std::max(1.0, std::abs(fd[k])))
              << fn.name << ": d output " << k << " / d input " << i << " (trial " << trial << ")";
        }
      }
    }
  }
}

}  // namespace
}  // namespace capsule::dynamics
