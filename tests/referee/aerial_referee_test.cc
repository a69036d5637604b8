// The aerial model (aerial_model.h) flown beside MuJoCo 2.2.2: the same robot file, the
// same initial state, the same rotor and tilt commands at every 1 ms step, RK4 on both
// sides (capsule's Rk4Step with the quaternion normalised after each step, as the
// simulator does; MuJoCo's mjINT_RK4). Open loop, no controller.
//
// capsule's model is given the assemblies' inertia MuJoCo's is built with and no
// propeller spin (MuJoCo's propellers do not turn), and a tilt command step is the
// servo's momentum-keeping impulse on both sides (capsule's AerialStep). With the
// assemblies' inertia near zero (kNearZeroInertia) the two are the same rigid body; with
// the robot file's, MuJoCo's servo turns the assemblies against the body and capsule's
// model has the same reaction: both must agree to the integrators' differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/rotor.h"
#include "mujoco_robot.h"
#include "support/default_robot.h"

namespace capsule::referee {
namespace {

using AI = dynamics::AerialIndex;
using dynamics::AerialState;

constexpr double kDeg = M_PI / 180;
// The assemblies' inertia about the shaft in the rigid-body cases, kg m^2: the servo's
// reaction is then 2 I_a theta / J_yy < 2e-11 rad at the tilts used here.
constexpr double kNearZeroInertia = 1e-12;

const robot::Robot& Robot() { return test_support::DefaultRobot(); }

struct AerialCommand {
  Vec2<double> motor = Vec2<double>::Zero();    // u_i in [0, 1]
  Vec2<double> tilt_rad = Vec2<double>::Zero(); // theta_cmd_i
};
using Schedule = std::function<AerialCommand(double t_s)>;

struct Comparison {
  double max_position_m = 0;   // largest |p_capsule - p_mujoco| over the run
  double max_attitude_deg = 0; // largest rotation between the two attitudes
  double travel_m = 0;         // capsule's |p(T) - p(0)|
  double turn_deg = 0;         // capsule's rotation from q(0) to q(T)
};

// The rotation angle between two attitudes, rad.
double AngleBetween(const Vec4<double>& a, const Vec4<double>& b) {
  const Vec4<double> rel = dynamics::QuaternionProduct(dynamics::QuaternionConjugate(a), b);
  return 2 * std::atan2(rel.tail<3>().norm(), std::abs(rel[0]));
}

// Flies capsule's model and MuJoCo's from x0 for duration_s at step dt_s; `each_step`
// (optional) sees both states after every step.
Comparison FlyBoth(double assembly_inertia, const AerialState<double>& x0, const Schedule& schedule,
                   double duration_s, double dt_s = 0.001,
                   const std::function<void(double, const AerialState<double>&, const AerialState<double>&)>&
                       each_step = {},
                   bool capsule_reaction = true) {
  dynamics::AerialParams<double> p = dynamics::AerialParamsFromRobot(Robot());
  // `capsule_reaction` false: capsule's assemblies without inertia (the deliberate-bug check).
  p.assembly_inertia_kg_m2 = capsule_reaction ? assembly_inertia : 0.0;
  p.rotor.spin_inertia_kg_m2 = 0;
  const double v = p.rotor.nominal_voltage_v;
  MjcfOptions options;
  options.assembly_inertia_kg_m2 = assembly_inertia;
  options.timestep_s = dt_s;
  MujocoRobot mj(Robot(), options);
  mj.SetAerialState(x0);
  AerialState<double> x = x0;
  Vec2<double> tilt_rate = Vec2<double>::Zero();  // x0's tilts at rest
  Comparison c;
  const int steps = static_cast<int>(std::lround(duration_s / dt_s));
  for (int k = 0; k < steps; ++k) {
    const AerialCommand cmd = schedule(k * dt_s);
    dynamics::AerialInput<double> u;
    u << cmd.motor, cmd.tilt_rad;
    x = dynamics::AerialStep(p, x, u, v, dt_s, &tilt_rate);
    const Vec2<double> steady(dynamics::SteadyThrust(p.rotor, cmd.motor[0], v),
                              dynamics::SteadyThrust(p.rotor, cmd.motor[1], v));
    mj.StepAir(steady, cmd.tilt_rad);
    const AerialState<double> y = mj.AerialStateNow();
    c.max_position_m = std::max(c.max_position_m, (x.head<3>() - y.head<3>()).norm());
    c.max_attitude_deg = std::max(
        c.max_attitude_deg, AngleBetween(x.segment<4>(AI::kQuaternion), y.segment<4>(AI::kQuaternion)) / kDeg);
    if (each_step) each_step((k + 1) * dt_s, x, y);
  }
  c.travel_m = (x.head<3>() - x0.head<3>()).norm();
  c.turn_deg = AngleBetween(x0.segment<4>(AI::kQuaternion), x.segment<4>(AI::kQuaternion)) / kDeg;
  return c;
}

AerialState<double> Hover() {
  return dynamics::HoverState(dynamics::AerialParamsFromRobot(Robot()), Vec3<double>(0, 0, 2));
}

double HoverCommand() {
  const dynamics::AerialParams<double> p = dynamics::AerialParamsFromRobot(Robot());
  return dynamics::CommandForThrust(p.rotor, p.mass_kg * p.gravity_mps2 / 2, p.rotor.nominal_voltage_v);
}

void Print(const char* name, const Comparison& c) {
  std::printf("%s: capsule vs MuJoCo over the run: position %.3g m, attitude %.3g deg (capsule travels %.2f m, "
              "turns %.1f deg)\n",
              name, c.max_position_m, c.max_attitude_deg, c.travel_m, c.turn_deg);
}

// Each tolerance is about 30 x the figure measured with Debian 12's MuJoCo 2.2.2 (stated
// beside it; docs/physics.md has the table): the rigid-body cases differ by rounding.
TEST(AerialReferee, DifferentialThrustAgreesWithMuJoCo) {
  const double u = HoverCommand();
  const Comparison c = FlyBoth(kNearZeroInertia, Hover(), [&](double) {
    return AerialCommand{Vec2<double>(u + 0.002, u - 0.002), Vec2<double>::Zero()};
  }, 1.5);
  Print("differential thrust", c);
  EXPECT_GT(c.turn_deg, 10.0);  // the case turns the robot
  EXPECT_LT(c.max_position_m, 1e-12);    // measured 2.9e-14 m
  EXPECT_LT(c.max_attitude_deg, 3e-12);  // measured 7.3e-14 deg
}

TEST(AerialReferee, CommonTiltAgreesWithMuJoCo) {
  const double u = HoverCommand();
  const Comparison c = FlyBoth(kNearZeroInertia, Hover(), [&](double) {
    return AerialCommand{Vec2<double>(u, u), Vec2<double>(0.5 * kDeg, 0.5 * kDeg)};
  }, 1.5);
  Print("common tilt", c);
  EXPECT_GT(c.turn_deg, 10.0);
  EXPECT_LT(c.max_position_m, 5e-10);    // measured 1.7e-11 m
  // measured 9.4e-11 deg: the near-zero assemblies' own servo reaction, 2 I_a theta / J_yy = 9.3e-11 deg
  EXPECT_LT(c.max_attitude_deg, 3e-9);
}

TEST(AerialReferee, DifferentialTiltAgreesWithMuJoCo) {
  const double u = HoverCommand();
  const Comparison c = FlyBoth(kNearZeroInertia, Hover(), [&](double) {
    return AerialCommand{Vec2<double>(u, u), Vec2<double>(0.25 * kDeg, -0.25 * kDeg)};
  }, 1.5);
  Print("differential tilt", c);
  EXPECT_GT(c.turn_deg, 10.0);
  EXPECT_LT(c.max_position_m, 1e-12);    // measured 3.2e-15 m
  EXPECT_LT(c.max_attitude_deg, 3e-12);  // measured 7.7e-14 deg
}

// From a moving, turning state, every input changing every millisecond (held between,
// so that runs at other steps see the same inputs).
AerialState<double> MovingState() {
  AerialState<double> x = Hover();
  x.segment<3>(AI::kVelocity) = Vec3<double>(4.5, -2.5, 1.0);
  x.segment<4>(AI::kQuaternion) = dynamics::QuaternionFromYawPitchRoll(0.3, 0.1, -0.15);
  x.segment<3>(AI::kRate) = Vec3<double>(0.2, -0.15, 0.3);
  x.segment<2>(AI::kTilt) = Vec2<double>(0.005, -0.005);
  return x;
}

AerialCommand CombinedManoeuvre(double t) {
  const double held = std::floor(t * 1000 + 1e-6) / 1000;
  const double u = HoverCommand();
  return AerialCommand{Vec2<double>(u + 0.003 * std::sin(4.4 * held), u + 0.003 * std::sin(3.1 * held + 1.0)),
                       Vec2<double>(0.01 * std::sin(3.0 * held), 0.01 * std::sin(2.3 * held + 0.5))};
}

// capsule's model alone at step dt_s, sampled every millisecond.
std::vector<AerialState<double>> FlyCapsule(const AerialState<double>& x0, const Schedule& schedule, double duration_s,
                                            double dt_s) {
  dynamics::AerialParams<double> p = dynamics::AerialParamsFromRobot(Robot());
  p.assembly_inertia_kg_m2 = kNearZeroInertia;  // as FlyBoth's rigid-body cases
  p.rotor.spin_inertia_kg_m2 = 0;
  const double v = p.rotor.nominal_voltage_v;
  const int per_ms = static_cast<int>(std::lround(0.001 / dt_s));
  std::vector<AerialState<double>> xs;
  AerialState<double> x = x0;
  Vec2<double> tilt_rate = Vec2<double>::Zero();
  for (int k = 0; k < std::lround(duration_s / dt_s); ++k) {
    const AerialCommand cmd = schedule(k * dt_s);
    dynamics::AerialInput<double> u;
    u << cmd.motor, cmd.tilt_rad;
    x = dynamics::AerialStep(p, x, u, v, dt_s, &tilt_rate);
    if ((k + 1) % per_ms == 0) xs.push_back(x);
  }
  return xs;
}

TEST(AerialReferee, CombinedManoeuvreFromAMovingStateAgreesAndConvergesWithTheStep) {
  // A reference: capsule's model at 0.05 ms. Against it, which side's 1 ms step errs.
  const std::vector<AerialState<double>> reference = FlyCapsule(MovingState(), CombinedManoeuvre, 1.5, 0.00005);
  const std::vector<AerialState<double>> capsule_1ms = FlyCapsule(MovingState(), CombinedManoeuvre, 1.5, 0.001);
  double capsule_error_m = 0, mujoco_error_m = 0;
  const Comparison c = FlyBoth(kNearZeroInertia, MovingState(), CombinedManoeuvre, 1.5, 0.001,
                               [&](double t, const AerialState<double>&, const AerialState<double>& y) {
                                 const size_t k = static_cast<size_t>(std::lround(t * 1000)) - 1;
                                 mujoco_error_m = std::max(mujoco_error_m, (y.head<3>() - reference[k].head<3>()).norm());
                                 capsule_error_m =
                                     std::max(capsule_error_m, (capsule_1ms[k].head<3>() - reference[k].head<3>()).norm());
                               });
  Print("combined manoeuvre, 1 ms", c);
  const Comparison half = FlyBoth(kNearZeroInertia, MovingState(), CombinedManoeuvre, 1.5, 0.0005);
  Print("combined manoeuvre, 0.5 ms", half);
  std::printf("combined manoeuvre: against capsule's model at 0.05 ms, capsule at 1 ms errs %.3g m, MuJoCo at 1 ms "
              "%.3g m\n", capsule_error_m, mujoco_error_m);
  EXPECT_GT(c.travel_m, 6.0);
  EXPECT_GT(c.turn_deg, 45.0);
  EXPECT_LT(c.max_position_m, 3e-6);     // measured 8.1e-8 m
  EXPECT_LT(c.max_attitude_deg, 3e-5);   // measured 1.2e-6 deg
  // The difference is MuJoCo's integrator's: capsule's 1 ms run is far closer to the fine
  // reference, and halving MuJoCo's step shrinks the difference (by ~4: MuJoCo's RK4
  // turns the attitude by the stages' mean body rate, second order in a changing axis).
  EXPECT_LT(capsule_error_m, mujoco_error_m / 100);
  EXPECT_LT(half.max_position_m, c.max_position_m / 3);
  EXPECT_LT(half.max_attitude_deg, c.max_attitude_deg / 3);
}

// With the robot file's assembly inertia I_w both servos turn each assembly by theta
// against the body. Angular momentum about y_B is kept (the tilt is common, so the motion
// stays in the x-z plane and the thrust's torque is the same on both sides), so the body
// pitches back by 2 I_w theta / J_yy on both sides. Deliberate-bug check: capsule's model
// without the assemblies' inertia (the rigid body) differs from MuJoCo by exactly that.
TEST(AerialReferee, RealAssemblyInertiaAgreesWithMuJoCo) {
  const double i_w = Robot().wheels.inertia_kg_m2;
  const double j_yy = Robot().body.inertia_kg_m2[1];
  const double u = HoverCommand();
  const double theta = 2 * kDeg;
  const Schedule common_tilt = [&](double) { return AerialCommand{Vec2<double>(u, u), Vec2<double>(theta, theta)}; };
  const Comparison c = FlyBoth(i_w, Hover(), common_tilt, 1.5);
  Print("real assembly inertia, common tilt 2 deg", c);
  EXPECT_LT(c.max_position_m, 1e-11);    // measured 2.1e-13 m
  EXPECT_LT(c.max_attitude_deg, 1e-9);   // measured 2.3e-11 deg

  double worst_misprediction = 0, largest_difference = 0;
  const Comparison rigid = FlyBoth(
      i_w, Hover(), common_tilt, 1.5, 0.001,
      [&](double, const AerialState<double>& x, const AerialState<double>& y) {
        // MuJoCo's attitude relative to capsule's: a turn about y_B in this planar case.
        const Vec4<double> rel = dynamics::QuaternionProduct(dynamics::QuaternionConjugate(Vec4<double>(x.segment<4>(AI::kQuaternion))),
                                                             Vec4<double>(y.segment<4>(AI::kQuaternion)));
        const double difference = 2 * std::atan2(rel[2], rel[0]);
        const double predicted = -2 * i_w / j_yy * x[AI::kTilt];
        worst_misprediction = std::max(worst_misprediction, std::abs(difference - predicted));
        largest_difference = std::max(largest_difference, std::abs(difference));
      },
      /*capsule_reaction=*/false);
  Print("the same, capsule without the assemblies' inertia", rigid);
  std::printf("without the reaction: pitch difference up to %.4f deg, predicted 2 I_w theta / J_yy = %.4f deg; "
              "worst misprediction %.3g deg\n",
              largest_difference / kDeg, 2 * i_w / j_yy * theta / kDeg, worst_misprediction / kDeg);
  EXPECT_GT(largest_difference, 0.9 * 2 * i_w / j_yy * theta);
  EXPECT_LT(worst_misprediction / kDeg, 1e-9);
  EXPECT_GT(rigid.max_attitude_deg, 1000 * c.max_attitude_deg);
}

}  // namespace
}  // namespace capsule::referee
