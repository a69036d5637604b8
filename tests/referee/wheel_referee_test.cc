// The wheel model (wheel_model.h) rolled beside MuJoCo 2.2.2: the same robot file, the
// same initial state and servo commands, RK4 at 1 ms on both sides; MuJoCo's wheels are
// spheres in soft contact with a plane (Friction(), noslip iterations; mjcf_writer.h), with
// the wheel model's rolling resistance and yaw damping added (mujoco_robot.h).
//   Open loop: from a steady roll of capsule's wheel model, the servo commands that hold
//   it (an unstable equilibrium: any difference grows), capsule's model by Rk4Step.
//   Closed loop: capsule's simulator (simulator.h, at 500 Hz with two 1 ms RK4 steps) on
//   one side; on the other the same onboard controller fed MuJoCo's state, its wheel
//   commands held over two 1 ms MuJoCo steps.
// Compared: the axle midpoint's horizontal position, the body's pitch and heading.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <tuple>

#include "capsule/control/onboard.h"
#include "capsule/control/simulator.h"
#include "capsule/control/terrain.h"
#include "capsule/control/wheel_controller.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/dynamics/wheel_ground_forces.h"
#include "capsule/dynamics/wheel_model.h"
#include "mujoco_robot.h"
#include "support/default_robot.h"

namespace capsule::referee {
namespace {

using WI = dynamics::WheelIndex;
using dynamics::WheelState;

constexpr double kDeg = M_PI / 180;
// The robot file's wheels.friction_coefficient (its source is stated there), MuJoCo's mu.
double Friction() { return test_support::DefaultRobot().wheels.friction_coefficient; }
constexpr double kSlope = 10 * kDeg;  // the paper's incline (IV-C)

// The robot file with the controllers at 500 Hz and two RK4 steps a period: 1 ms steps.
robot::Robot RefereeRobot() {
  robot::Robot r = test_support::DefaultRobot();
  r.sim.control_rate_hz = 500;
  r.sim.substeps = 2;
  // The controllers see the truth on both sides: the referee compares the plants.
  r.sim.estimator_in_loop = 0;
  return r;
}

MjcfOptions GroundOptions(double slope_rad) {
  MjcfOptions o;
  o.noslip_iterations = 20;
  o.assembly_inertia_kg_m2 = test_support::DefaultRobot().wheels.inertia_kg_m2;
  o.wheel_servos = true;
  o.ground_slope_rad = slope_rad;
  o.friction = Friction();
  return o;
}

struct Comparison {
  double max_distance_m = 0;  // largest horizontal distance between the two axle midpoints
  double max_pitch_deg = 0;
  double max_yaw_deg = 0;
  double travel_m = 0;        // capsule's axle, from start to end
  double pitch_range_deg = 0; // capsule's largest |pitch - initial pitch|
};

void Update(Comparison* c, const Vec2<double>& xy_capsule, const Vec2<double>& xy_mujoco, double pitch_capsule,
            double pitch_mujoco, double yaw_capsule, double yaw_mujoco, double pitch0) {
  c->max_distance_m = std::max(c->max_distance_m, (xy_capsule - xy_mujoco).norm());
  c->max_pitch_deg = std::max(c->max_pitch_deg, std::abs(pitch_capsule - pitch_mujoco) / kDeg);
  c->max_yaw_deg = std::max(c->max_yaw_deg, std::abs(dynamics::WrapAngle(yaw_capsule - yaw_mujoco)) / kDeg);
  c->pitch_range_deg = std::max(c->pitch_range_deg, std::abs(pitch_capsule - pitch0) / kDeg);
}

void Print(const char* name, const Comparison& c, const MujocoRobot& mj) {
  std::printf("%s: capsule vs MuJoCo: axle %.3g m, pitch %.3g deg, heading %.3g deg (capsule rolls %.3f m, pitch "
              "moves up to %.1f deg; MuJoCo's contact settled %.2g m deep)\n",
              name, c.max_distance_m, c.max_pitch_deg, c.max_yaw_deg, c.travel_m, c.pitch_range_deg,
              mj.settle_depth_m());
}

// ---------------------------------------------------------------------------- open loop

using WheelFlow = std::function<WheelState<double>(const WheelState<double>&, const dynamics::WheelInput<double>&)>;

// capsule's wheel model with the yaw-pitch coupling it neglects, on flat ground with the
// rotors off (test-only, to tell that coupling from the other differences). The body's
// COM is a = l sin(delta') ahead of the axle and its roll and yaw inertias differ by
// dI = I_b,xx - I_b,zz; with m_l = M_b l, the kinetic energy gains
// 1/2 (m_l l sin^2 delta' + dI sin^2 delta) psi_dot^2 and the rolling constraint adds the
// centripetal terms:
//   s:     ... - m_l sin(delta') psi_dot^2                     (the COM ahead of the axle)
//   delta: ... - (m_l l sin delta' cos delta' + dI sin delta cos delta) psi_dot^2
//   psi:   (I_psi + m_l l sin^2 delta' + dI sin^2 delta) psi_ddot
//            + 2 (m_l l sin delta' cos delta' + dI sin delta cos delta) delta_dot psi_dot
//            + m_l sin(delta') s_dot psi_dot = d/(2r) (tau_2 - tau_1) - c_psi psi_dot
WheelState<double> WheelDerivativeWithYawPitchCoupling(const dynamics::WheelParams<double>& p, double roll_minus_yaw_inertia,
                                                        const WheelState<double>& x, const dynamics::WheelInput<double>& u) {
  WheelState<double> dx = dynamics::WheelDerivative(p, x, u, dynamics::WheelEnvironment<double>{});
  const Vec2<double> tau = dynamics::ServoTorque(p, x, u);
  const double pitch = x[WI::kPitch] + p.body_com_angle_rad;
  const double ml = p.body_mass_kg * p.body_com_distance_m, l = p.body_com_distance_m, r = p.wheel_radius_m;
  const double di = roll_minus_yaw_inertia;
  const double yaw_rate = x[WI::kYawRate], pitch_rate = x[WI::kPitchRate], speed = x[WI::kSpeed];
  const double product = ml * l * std::sin(pitch) * std::cos(pitch) + di * std::sin(x[WI::kPitch]) * std::cos(x[WI::kPitch]);
  const double normal = p.total_mass_kg * p.gravity_mps2;
  const double rolling = p.rolling_resistance * normal * std::tanh(speed / 0.01);
  const double m11 = p.total_mass_kg + 2 * p.wheel_inertia_kg_m2 / (r * r);
  const double m12 = ml * std::cos(pitch), m22 = p.body_pitch_inertia_kg_m2 + ml * l;
  const double b1 = (tau[0] + tau[1]) / r + ml * std::sin(pitch) * (pitch_rate * pitch_rate + yaw_rate * yaw_rate) - rolling;
  const double b2 = -(tau[0] + tau[1]) + ml * p.gravity_mps2 * std::sin(pitch) + product * yaw_rate * yaw_rate;
  const double det = m11 * m22 - m12 * m12;
  dx[WI::kSpeed] = (m22 * b1 - m12 * b2) / det;
  dx[WI::kPitchRate] = (m11 * b2 - m12 * b1) / det;
  const double yaw_inertia = p.yaw_inertia_kg_m2 + ml * l * std::sin(pitch) * std::sin(pitch) +
                             di * std::sin(x[WI::kPitch]) * std::sin(x[WI::kPitch]);
  dx[WI::kYawRate] = (p.track_m / (2 * r) * (tau[1] - tau[0]) - p.yaw_damping_n_m_s * yaw_rate -
                      2 * product * pitch_rate * yaw_rate - ml * std::sin(pitch) * speed * yaw_rate) /
                     yaw_inertia;
  return dx;
}

// I_b,xx - I_b,zz of the body without the wheel assemblies (as mjcf_writer.h splits the
// robot file's J: the assemblies at r_i, the body's COM at p_b).
double BodyRollMinusYawInertia(const robot::Robot& r) {
  const double m_w = r.wheels.mass_kg, m_b = r.body.mass_kg - 2 * m_w;
  const double x = -r.geometry.com_offset_x_m, z = r.geometry.rotor_height_m;
  const double px = -2 * m_w * x / m_b, pz = -2 * m_w * z / m_b;
  // (J_xx - J_zz) - 2 m_w ((y^2 + z^2) - (x^2 + y^2)) - m_b ((py^2 + pz^2) - (px^2 + py^2))
  return (r.body.inertia_kg_m2[0] - r.body.inertia_kg_m2[2]) - 2 * m_w * (z * z - x * x) - m_b * (pz * pz - px * px);
}

struct OpenLoopOptions {
  int noslip_iterations = 20;      // 0: MuJoCo's soft friction
  double wheel_radius_offset_m = 0; // MuJoCo's sphere larger than the robot file's wheel
  WheelFlow capsule_flow;           // empty: capsule's wheel model
};

Comparison RollOpenLoop(const char* name, double slope_rad, const WheelState<double>& x0, const Vec2<double>& command,
                        double duration_s, const OpenLoopOptions& how = {}) {
  const WheelFlow& capsule_flow = how.capsule_flow;
  const robot::Robot robot = RefereeRobot();
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(robot);
  dynamics::WheelEnvironment<double> env;
  env.slope_rad = slope_rad;
  const WheelFlow flow = capsule_flow ? capsule_flow
                                      : WheelFlow([&](const WheelState<double>& s, const dynamics::WheelInput<double>& u) {
                                          return dynamics::WheelDerivative(p, s, u, env);
                                        });
  MjcfOptions options = GroundOptions(slope_rad);
  options.noslip_iterations = how.noslip_iterations;
  options.wheel_radius_offset_m = how.wheel_radius_offset_m;
  MujocoRobot mj(robot, options);
  mj.SetWheelState(x0);
  const double dt = mj.timestep_s();
  WheelState<double> x = x0;
  Comparison c;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  for (int k = 0; k < steps; ++k) {
    x = dynamics::Rk4Step(x, dt, [&](const WheelState<double>& s) { return flow(s, command); });
    mj.StepWheel(command);
    const WheelState<double> y = mj.WheelStateNow();
    Update(&c, x.head<2>(), y.head<2>(), x[WI::kPitch], y[WI::kPitch], x[WI::kYaw], y[WI::kYaw], x0[WI::kPitch]);
  }
  c.travel_m = (x.head<2>() - x0.head<2>()).norm();
  Print(name, c, mj);
  return c;
}

// A steady roll of capsule's wheel model at speed v and yaw rate psi_dot on slope beta:
// the pitch at which the body rides (BalancePitch), and the servo commands whose torques
// hold it, tau_1 + tau_2 = M_b g l sin(delta') and d/(2r) (tau_2 - tau_1) = c_psi psi_dot.
struct SteadyRoll {
  WheelState<double> x0;
  Vec2<double> command;
};

SteadyRoll Steady(double slope_rad, double speed_mps, double yaw_rate_rad_s) {
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(RefereeRobot());
  SteadyRoll s;
  s.x0 = WheelState<double>::Zero();
  s.x0[WI::kPitch] = control::BalancePitch(p, slope_rad, 0, speed_mps);
  s.x0[WI::kSpeed] = speed_mps;
  s.x0[WI::kYawRate] = yaw_rate_rad_s;
  const double tau_sum =
      p.body_mass_kg * p.gravity_mps2 * p.body_com_distance_m * std::sin(s.x0[WI::kPitch] + p.body_com_angle_rad);
  const double tau_difference = 2 * p.wheel_radius_m / p.track_m * p.yaw_damping_n_m_s * yaw_rate_rad_s;
  const Vec2<double> relative = dynamics::ServoRelativeSpeed(p, s.x0);
  s.command = relative + Vec2<double>(tau_sum - tau_difference, tau_sum + tau_difference) / (2 * p.servo_gain_n_m_s);
  return s;
}

TEST(WheelReferee, SteadyRollIsAnEquilibriumOfTheWheelModel) {
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(RefereeRobot());
  for (const auto& [slope, speed, yaw_rate] : {std::tuple{0.0, 0.5, 0.0}, {0.0, 0.5, 1.0}, {kSlope, 0.3, 0.0}}) {
    const SteadyRoll s = Steady(slope, speed, yaw_rate);
    dynamics::WheelEnvironment<double> env;
    env.slope_rad = slope;
    const WheelState<double> dx = dynamics::WheelDerivative(p, s.x0, s.command, env);
    EXPECT_NEAR(dx[WI::kSpeed], 0, 1e-12);
    EXPECT_NEAR(dx[WI::kPitchRate], 0, 1e-12);
    EXPECT_NEAR(dx[WI::kYawRate], 0, 1e-12);
  }
}

// Measured with MuJoCo 2.2.2: axle 2.9e-5 m, pitch 0.019 deg over 0.5 m. That is the
// contact's compliance: the sphere rests 7.2e-6 m deep and rolls about the middle of its
// penetration, r - 3.6e-6 m (2.6e-5 of the distance); with the sphere made 3.6e-6 m larger
// the two agree to 1.1e-7 m and 7e-5 deg. With MuJoCo's soft friction (no noslip
// iterations) the loaded wheels creep: 1.7e-4 m, 0.11 deg.
TEST(WheelReferee, OpenLoopOnFlatGroundAgreesWithMuJoCo) {
  const SteadyRoll s = Steady(0, 0.5, 0);
  const Comparison c = RollOpenLoop("open loop, flat", 0, s.x0, s.command, 1.0);
  EXPECT_GT(c.travel_m, 0.4);
  EXPECT_LT(c.max_distance_m, 1e-4);
  EXPECT_LT(c.max_pitch_deg, 0.06);
  OpenLoopOptions compensated;
  compensated.wheel_radius_offset_m = 3.6e-6;
  const Comparison r = RollOpenLoop("open loop, flat, MuJoCo's sphere 3.6e-6 m larger", 0, s.x0, s.command, 1.0, compensated);
  EXPECT_LT(r.max_distance_m, 1e-6);
  EXPECT_LT(r.max_pitch_deg, 1e-3);
  OpenLoopOptions soft;
  soft.noslip_iterations = 0;
  const Comparison creep = RollOpenLoop("open loop, flat, MuJoCo's soft friction", 0, s.x0, s.command, 1.0, soft);
  EXPECT_GT(creep.max_distance_m, c.max_distance_m);  // the creep is MuJoCo's, on top
}

// Measured: axle 7.0e-5 m, pitch 0.034 deg over 0.3 m.
TEST(WheelReferee, OpenLoopOnTheSlopeAgreesWithMuJoCo) {
  const SteadyRoll s = Steady(kSlope, 0.3, 0);
  const Comparison c = RollOpenLoop("open loop, 10 deg slope", kSlope, s.x0, s.command, 1.0);
  EXPECT_GT(c.travel_m, 0.2);
  EXPECT_LT(c.max_distance_m, 2e-4);
  EXPECT_LT(c.max_pitch_deg, 0.1);
}

// Turning, the two differ by what the wheel model neglects: the body's COM, a = l sin(delta')
// ahead of the axle, and its roll-yaw inertia difference couple yaw and pitch
// (WheelDerivativeWithYawPitchCoupling). Measured: capsule's model 1.9e-3 m, pitch 0.85 deg,
// heading 0.069 deg over 0.5 m; with the coupling added 6.5e-4 m, 0.16 deg, 0.0012 deg.
TEST(WheelReferee, OpenLoopTurnDiffersFromMuJoCoByTheNeglectedYawPitchCoupling) {
  const SteadyRoll s = Steady(0, 0.5, 1.0);
  const Comparison c = RollOpenLoop("open loop, turn 1 rad/s", 0, s.x0, s.command, 1.0);
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(RefereeRobot());
  const double di = BodyRollMinusYawInertia(RefereeRobot());
  OpenLoopOptions coupling;
  coupling.capsule_flow = [&](const WheelState<double>& x, const dynamics::WheelInput<double>& u) {
    return WheelDerivativeWithYawPitchCoupling(p, di, x, u);
  };
  const Comparison coupled =
      RollOpenLoop("open loop, turn 1 rad/s, capsule's model with the yaw-pitch coupling", 0, s.x0, s.command, 1.0, coupling);
  EXPECT_GT(c.travel_m, 0.4);
  EXPECT_LT(c.max_distance_m, 6e-3);
  EXPECT_LT(c.max_pitch_deg, 2.5);
  EXPECT_LT(c.max_yaw_deg, 0.2);
  // The coupling accounts for most of it.
  EXPECT_LT(coupled.max_yaw_deg, c.max_yaw_deg / 10);
  EXPECT_LT(coupled.max_pitch_deg, c.max_pitch_deg / 3);
  EXPECT_LT(coupled.max_distance_m, c.max_distance_m / 2);
}

// ---------------------------------------------------------------------------- closed loop

control::Reference Drive(double speed_mps, double yaw_rate_rad_s, double lean_rad) {
  control::Reference ref;
  ref.locomotion = control::Locomotion::kWheel;
  ref.forward_speed_mps = speed_mps;
  ref.yaw_rate_rad_s = yaw_rate_rad_s;
  ref.wheel_feed_forward.pitch_rad = lean_rad;
  return ref;
}

control::OnboardInputs Measure(const MujocoRobot& mj, double battery_v) {
  control::OnboardInputs in;
  in.ground_contact = true;
  in.nav.p_W = mj.ComPosition_W();
  in.nav.v_W = mj.ComVelocity_W();
  in.nav.q_WB = mj.Attitude_WB();
  in.nav.w_B = mj.BodyRate_B();
  in.nav.battery_v = battery_v;
  // As the simulator measures on the ground (Simulator::Measure).
  const double pitch = dynamics::YawPitchRollFromQuaternion(in.nav.q_WB)[1];
  in.wheel.pitch_rad = pitch;
  in.wheel.pitch_rate_rad_s = in.nav.w_B[1];
  in.wheel.yaw_rate_rad_s = in.nav.w_B[2] * std::cos(pitch) - in.nav.w_B[0] * std::sin(pitch);
  in.wheel.servo_angle_rad = mj.WheelStateNow().segment<2>(WI::kServo);
  in.wheel.servo_rate_rad_s = mj.ShaftRate_rad_s();
  return in;
}

struct ClosedLoopStep {
  double t_s;
  const control::Simulator& sim;
  control::SimEvent event;  // what capsule's step did
  const MujocoRobot& mj;
  const control::ActuatorCommand& mujoco_cmd;
};

// Rolls capsule's simulator and MuJoCo under the same onboard controller from rest at
// `pitch0` on ground of slope `slope_rad` (rising along +x, heading +x).
Comparison RollClosedLoop(const char* name, double slope_rad, double pitch0,
                          const std::function<control::Reference(double)>& reference, double duration_s,
                          const std::function<void(const ClosedLoopStep&)>& each_step = {},
                          const robot::Robot& robot = RefereeRobot()) {
  const control::ProfileTerrain ground({{-100.0, -100.0 * std::tan(slope_rad)}, {100.0, 100.0 * std::tan(slope_rad)}});
  control::InitialState initial;
  initial.pitch_rad = pitch0;
  control::Simulator sim(robot, ground, initial);
  MujocoRobot mj(robot, GroundOptions(slope_rad));
  WheelState<double> at_rest = WheelState<double>::Zero();
  at_rest[WI::kPitch] = pitch0;
  mj.SetWheelState(at_rest);
  control::OnboardController onboard(robot, formats::Mode::kWheel);
  const int substeps = robot.sim.substeps;
  Comparison c;
  const int steps = static_cast<int>(std::lround(duration_s * robot.sim.control_rate_hz));
  for (int k = 0; k < steps; ++k) {
    const double t = k / robot.sim.control_rate_hz;
    const control::Reference ref = reference(t);
    const bool running = !sim.crashed();
    const control::SimEvent event = sim.Step(ref);
    const control::ActuatorCommand cmd = onboard.Update(ref, Measure(mj, sim.last_row().battery_v));
    for (int j = 0; j < substeps; ++j) mj.StepWheel(cmd.servo_cmd);
    const WheelState<double> y = mj.WheelStateNow();
    const double yaw = dynamics::YawPitchRollFromQuaternion(sim.Attitude_WB())[0];
    // Compared while capsule's run goes on (a kWheelLifted ends it).
    if (running) Update(&c, sim.CentrePosition_W().head<2>(), y.head<2>(), sim.Pitch(), y[WI::kPitch], yaw, y[WI::kYaw], pitch0);
    if (each_step) each_step({t + 1 / robot.sim.control_rate_hz, sim, event, mj, cmd});
  }
  c.travel_m = sim.CentrePosition_W().head<2>().norm();
  Print(name, c, mj);
  return c;
}

// Speed ramped from 0 to v over ramp_s, then held.
double Ramp(double t, double v, double ramp_s) { return v * std::min(1.0, t / ramp_s); }

// Measured: axle 4.1e-5 m, pitch 0.0040 deg over 1.76 m (the contact's rolling radius,
// r - 3.6e-6 m: 4.5e-5 m over the distance).
TEST(WheelReferee, ClosedLoopOnFlatGroundAgreesWithMuJoCo) {
  const Comparison c =
      RollClosedLoop("closed loop, flat", 0, 0, [](double t) { return Drive(Ramp(t, 0.5, 1.0), 0, 0); }, 4.0);
  EXPECT_GT(c.travel_m, 1.0);
  EXPECT_LT(c.max_distance_m, 1.5e-4);
  EXPECT_LT(c.max_pitch_deg, 0.015);
}

TEST(WheelReferee, ClosedLoopOnTheSlopeAgreesWithMuJoCo) {
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(RefereeRobot());
  const double lean = control::BalancePitch(p, kSlope, 0, 0) - control::BalancePitch(p, 0, 0, 0);
  const double pitch0 = control::BalancePitch(p, kSlope, 0, 0);
  const Comparison c = RollClosedLoop("closed loop, 10 deg slope", kSlope, pitch0,
                                      [&](double t) { return Drive(Ramp(t, 0.3, 2.0), 0, lean); }, 4.0);
  // Measured: axle 1.5e-5 m, pitch 0.0089 deg over 0.89 m.
  EXPECT_GT(c.travel_m, 0.5);
  EXPECT_LT(c.max_distance_m, 5e-5);
  EXPECT_LT(c.max_pitch_deg, 0.03);
}

TEST(WheelReferee, ClosedLoopTurnAtOneRadianPerSecondAgreesWithMuJoCo) {
  const Comparison c = RollClosedLoop(
      "closed loop, turn 1 rad/s", 0, 0,
      [](double t) { return Drive(Ramp(t, 0.5, 1.0), t < 1.0 ? 0.0 : std::min(1.0, t - 1.0), 0); }, 4.0);
  // Measured: axle 1.4e-3 m, pitch 0.044 deg, heading 0.048 deg over 1.24 m: the
  // neglected yaw-pitch coupling (OpenLoopTurnDiffersFromMuJoCoByTheNeglectedYawPitchCoupling).
  EXPECT_GT(c.travel_m, 1.0);
  EXPECT_LT(c.max_distance_m, 5e-3);
  EXPECT_LT(c.max_pitch_deg, 0.15);
  EXPECT_LT(c.max_yaw_deg, 0.15);
}


// ---------------------------------------------------------------------------- the hard ramp

struct RampMeasurement {
  double lean_asked_deg = 0;       // the feed-forward's largest lean (the pitch reference's limit is 35 deg)
  double capsule_min_normal_n = 0, capsule_max_normal_n = 0;  // per wheel, the simulator's GroundForces
  double capsule_max_friction_ratio = 0;                      // the simulator's FrictionNeeded
  double capsule_event_s = -1;                                // kWheelLifted or kWheelSlipped, the first
  std::string capsule_event;
  double mujoco_first_lift_s = -1;                            // first step a wheel has no contact
  double mujoco_lifted_s = 0;                                 // time with a wheel off the ground
  double mujoco_max_friction_ratio = 0;                       // |f_t| / N with N > 1 N (mu = Friction(): slipping)
  double max_command_step_rad_s = 0;  // capsule's wheel command, largest change between steps after t = 0.6 s
  int command_jumps = 0;   // steps whose wheel command moved > 1 rad/s from the step before (0.6-1.4 s)
  Comparison c;
};

// From rest at pitch0 on the slope, the reference(t) of capsule's onboard controller on
// both sides, for 2.5 s: capsule's ground forces and events, MuJoCo's contacts.
// With CAPSULE_REFEREE_CSV_DIR set, the run's time series goes to <dir>/<csv_name>
// (tests/referee/plot_hard_ramp.gp draws it).
RampMeasurement MeasureContact(const char* name, const robot::Robot& robot, double slope_rad, double pitch0,
                               const std::function<control::Reference(double)>& reference, const std::string& csv_name) {
  const char* csv_dir = std::getenv("CAPSULE_REFEREE_CSV_DIR");
  std::ofstream csv;
  if (csv_dir) {
    csv.open(std::string(csv_dir) + "/" + csv_name);
    csv << "t_s,pitch_capsule_deg,pitch_mujoco_deg,normal1_capsule_n,normal1_mujoco_n,wheel1_cmd_capsule_rad_s,"
           "wheel1_cmd_mujoco_rad_s\n";
  }
  RampMeasurement m;
  m.capsule_min_normal_n = 1e9;
  m.capsule_max_normal_n = -1e9;
  double last_command = 0;
  const double dt = 1 / robot.sim.control_rate_hz;
  m.c = RollClosedLoop(name, slope_rad, pitch0, reference, 2.5,
                       [&](const ClosedLoopStep& st) {
                         const dynamics::WheelInput<double> u = st.sim.last_row().wheel_cmd_rad_s;
                         const dynamics::WheelGroundForces<double>& f = st.sim.ground_forces();
                         if (m.capsule_event_s < 0) {
                           m.capsule_min_normal_n = std::min(m.capsule_min_normal_n, f.normal_n.minCoeff());
                           m.capsule_max_normal_n = std::max(m.capsule_max_normal_n, f.normal_n.maxCoeff());
                           if (f.normal_n.minCoeff() > 0) {
                             m.capsule_max_friction_ratio = std::max(m.capsule_max_friction_ratio, st.sim.FrictionNeeded().maxCoeff());
                           }
                         }
                         if (m.capsule_event_s < 0 &&
                             (st.event == control::SimEvent::kWheelLifted || st.event == control::SimEvent::kWheelSlipped)) {
                           m.capsule_event_s = st.t_s;
                           m.capsule_event = st.sim.event_reason();
                         }
                         const MujocoWheelForces w = st.mj.WheelForces();
                         if (!w.in_contact[0] || !w.in_contact[1]) {
                           if (m.mujoco_first_lift_s < 0) m.mujoco_first_lift_s = st.t_s;
                           m.mujoco_lifted_s += dt;
                         }
                         for (int i = 0; i < 2; ++i) {
                           if (w.normal_n[i] > 1) {
                             m.mujoco_max_friction_ratio = std::max(m.mujoco_max_friction_ratio, w.friction_n[i] / w.normal_n[i]);
                           }
                         }
                         if (st.t_s > 0.6 && !st.sim.crashed()) {
                           m.max_command_step_rad_s = std::max(m.max_command_step_rad_s, std::abs(u[0] - last_command));
                         }
                         if (st.t_s > 0.6 && st.t_s < 1.4 && std::abs(u[0] - last_command) > 1.0) ++m.command_jumps;
                         if (csv.is_open()) {
                           csv << st.t_s << "," << st.sim.Pitch() / kDeg << "," << st.mj.WheelStateNow()[WI::kPitch] / kDeg << ","
                               << f.normal_n[0] << "," << w.normal_n[0] << "," << u[0] << "," << st.mujoco_cmd.servo_cmd[0] << "\n";
                         }
                         last_command = u[0];
                       },
                       robot);
  std::printf("%s: capsule's normal force per wheel %.1f .. %.1f N, friction need up to %.2f of N; capsule's event: %s; "
              "MuJoCo's wheels first off the ground at %.3f s, off for %.3f s in all, friction up to %.2f of N (mu %.1f); "
              "capsule's wheel command moves up to %.2f rad/s a step after 0.6 s, > 1 rad/s on %d of the %d steps in "
              "0.6-1.4 s\n",
              name, m.capsule_min_normal_n, m.capsule_max_normal_n, m.capsule_max_friction_ratio,
              m.capsule_event_s < 0 ? "none" : m.capsule_event.c_str(), m.mujoco_first_lift_s, m.mujoco_lifted_s,
              m.mujoco_max_friction_ratio, Friction(), m.max_command_step_rad_s, m.command_jumps,
              static_cast<int>(std::lround(0.8 * robot.sim.control_rate_hz)));
  return m;
}

// Up the 10 degree slope from rest, the speed ramped 0 -> 0.6 m/s over 1 s from t = 0.5 s,
// the follower's feed-forward lean BalancePitch(beta, a, v) - BalancePitch(0, 0, 0) with
// the ramp's 0.6 m/s^2: it asks for 39.7 deg, beyond the 35 deg limit, and steps by 21 deg
// where the ramp starts.
RampMeasurement HardRamp(const char* name, const robot::Robot& robot, const std::string& csv_name) {
  const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(robot);
  const double v_max = 0.6, start_s = 0.5, ramp_s = 1.0;
  double lean_asked = 0;
  auto reference = [&](double t) {
    const double accel = t > start_s && t < start_s + ramp_s ? v_max / ramp_s : 0.0;
    const double speed = v_max * std::clamp((t - start_s) / ramp_s, 0.0, 1.0);
    const double lean = control::BalancePitch(p, kSlope, accel, speed) - control::BalancePitch(p, 0, 0, 0);
    lean_asked = std::max(lean_asked, lean / kDeg);
    return Drive(speed, 0, lean);
  };
  RampMeasurement m = MeasureContact(name, robot, kSlope, control::BalancePitch(p, kSlope, 0, 0), reference, csv_name);
  m.lean_asked_deg = lean_asked;
  std::printf("%s: the feed-forward asks for %.1f deg of lean (limit %.0f deg)\n", name, m.lean_asked_deg,
              robot.control.terrestrial.max_pitch_ref_deg);
  return m;
}

// The hard ramp: the controller moves the feed-forward lean at a bounded rate and keeps the
// velocity feedback's fast part beyond the reference's limit (wheel_controller.h), so the
// servos' saturation throws it into no limit cycle and the normal force stays positive:
// capsule reports no event, MuJoCo's wheels stay on the ground, and the two agree.
// Measured, 500 Hz: capsule's N 6.6 .. 11.6 N per wheel, MuJoCo's wheels never off, its
// friction up to 0.37 of N; the runs 4.5 mm and 6.8 deg apart (the servos' saturation:
// capsule's follows the torque-speed curve, MuJoCo's has the flat force range +-tau_s).
TEST(WheelReferee, HardSlopeRampKeepsContactAndAgreesWithMuJoCo) {
  const RampMeasurement m = HardRamp("hard ramp, 500 Hz", RefereeRobot(), "hard_ramp_500hz.csv");
  EXPECT_GT(m.lean_asked_deg, RefereeRobot().control.terrestrial.max_pitch_ref_deg);
  EXPECT_LT(m.capsule_event_s, 0.0) << m.capsule_event;
  EXPECT_GT(m.capsule_min_normal_n, 5.0);
  EXPECT_LT(m.capsule_max_friction_ratio, Friction());
  EXPECT_LT(m.mujoco_first_lift_s, 0.0);
  EXPECT_EQ(m.command_jumps, 0);
  EXPECT_LT(m.max_command_step_rad_s, 1.0);
  EXPECT_GT(m.c.travel_m, 0.5);
  EXPECT_LT(m.c.max_distance_m, 1e-2);
  EXPECT_LT(m.c.max_pitch_deg, 8.0);
}

// Where no controller keeps contact: on flat ground from rest, the speed reference steps
// from 0 to 1 m/s at t = 0.5 s and the pitch reference jumps to its 35 deg limit at once.
// The wheel model's motion then needs more than the ground gives: capsule's simulator
// reports it (kWheelSlipped, or kWheelLifted, which ends the run) within 20 ms of MuJoCo's
// wheels leaving the ground. Measured: capsule's kWheelSlipped at 0.501 s (mu 1.72 needed,
// 1.0 there), MuJoCo's wheels off at 0.502 s for 30 ms, its friction at mu.
TEST(WheelReferee, ASpeedStepNeedsMoreThanTheGroundGivesAndCapsuleReportsItWhenMuJoCosWheelsLeave) {
  const RampMeasurement m = MeasureContact("speed step to 1 m/s, flat, 500 Hz", RefereeRobot(), 0, 0,
                                           [](double t) { return Drive(t < 0.5 ? 0.0 : 1.0, 0, 0); }, "speed_step.csv");
  ASSERT_GE(m.capsule_event_s, 0.0);
  ASSERT_GE(m.mujoco_first_lift_s, 0.0);
  EXPECT_NEAR(m.capsule_event_s, m.mujoco_first_lift_s, 0.020);
  EXPECT_GT(m.mujoco_max_friction_ratio, 0.99 * Friction());  // MuJoCo's wheels slip too
}

}  // namespace
}  // namespace capsule::referee
