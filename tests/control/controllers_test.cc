// The controller criteria of docs/control.md, "Controllers", each checked in closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>

#include "capsule/control/aerial_controller.h"
#include "capsule/control/scenarios.h"
#include "capsule/control/simulator.h"
#include "capsule/dynamics/aerial_model.h"
#include "capsule/dynamics/integrator.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"
#include "support/units.h"

namespace capsule::control {

using formats::Mode;

namespace {

using AI = dynamics::AerialIndex;
using test_support::DefaultRobot;
using test_support::kDeg;

Vec3<double> FromArrayForTest(const std::array<double, 3>& a) { return Vec3<double>(a[0], a[1], a[2]); }

Reference WheelRef(double v, double yaw_rate = 0) {
  Reference r;
  r.forward_speed_mps = v;
  r.yaw_rate_rad_s = yaw_rate;
  return r;
}

TEST(AerialControl, HoverHoldsPositionWithin2cm) {
  const ScenarioResult r = RunScenario("hover", DefaultRobot());
  ASSERT_FALSE(r.metrics.empty());
  EXPECT_EQ(r.metrics[1].first, "max_position_error_m");
  std::cout << "hover: max position error over 10 s " << r.metrics[1].second << " m\n";
  EXPECT_LT(r.metrics[1].second, 0.02);
  EXPECT_FALSE(r.crashed);
}

TEST(AerialControl, HoverHoldsPositionAfterAnOffset) {
  const ProfileTerrain ground = FlatTerrain();
  InitialState init;
  init.mode = Mode::kAir;
  init.p_WB = Vec3<double>(0.3, -0.2, 1.2);
  Simulator sim(DefaultRobot(), ground, init);
  Reference ref;
  ref.locomotion = Locomotion::kAir;
  ref.air.p_W = Vec3<double>(0, 0, 1.0);
  double max_late_error = 0;
  for (int k = 0; k < 4000; ++k) {
    sim.Step(ref);
    if (sim.time_s() > 5) max_late_error = std::max(max_late_error, (sim.ComPosition_W() - ref.air.p_W).norm());
  }
  std::cout << "hover from a 0.36 m offset: max error after 5 s " << max_late_error << " m\n";
  EXPECT_LT(max_late_error, 0.02);
}

// The servo encoders' and the ESCs' readings of an aerial state (what the onboard passes on).
void SetActuatorReadings(const dynamics::AerialParams<double>& p, const dynamics::AerialState<double>& x,
                         const Vec2<double>& tilt_rate, NavigationEstimate* est) {
  est->tilt_rad = x.segment<2>(AI::kTilt);
  est->tilt_rate_rad_s = tilt_rate;
  for (int i = 0; i < 2; ++i) est->rotor_speed_rad_s[i] = dynamics::RotorSpeed(p.rotor, x[AI::kThrust + i]);
}

// The plant: the rigid body the controllers were first tuned on (I_a = I_p = 0), or the
// body with its assemblies and spinning propellers (aerial_model.h).
enum class Plant { kRigidBody, kFull };
// The rate loop's measured rate: the body's (the controller given no servo or ESC
// readings), or the angular momentum over J (AerialController::MomentumRate_B).
enum class RateLoop { kBodyRate, kMomentum };
// What the loops see: the true state (the loops driven directly against the aerial
// model), or the onboard estimator's output in the closed-loop simulator (simulator.h:
// the simulated IMU and motion capture, the full plant, the momentum loop).
enum class Feedback { kTruth, kEstimator };
// An estimator run's IMU: the robot file's `sim` figures, or the ICM20608's noise (the
// robot file's comments) with a bias and a 5 ms delay, as docs/control.md's noisy runs.
enum class Imu { kRobotFile, kIcm20608 };

struct Loop {
  Plant plant = Plant::kFull;
  RateLoop rate = RateLoop::kMomentum;
  Feedback feedback = Feedback::kTruth;
  Imu imu = Imu::kRobotFile;
  unsigned seed = 1;  // the sensors' noise and biases
};
const Loop kIdeal{Plant::kRigidBody, RateLoop::kBodyRate, Feedback::kTruth};
Loop Estimated(Imu imu, unsigned seed = 1) {
  return Loop{Plant::kFull, RateLoop::kMomentum, Feedback::kEstimator, imu, seed};
}

robot::Robot WithImu(Imu imu) {
  robot::Robot r = DefaultRobot();
  if (imu == Imu::kIcm20608) {
    r.sim.gyro_noise_rad_s = 0.002;
    r.sim.accel_noise_mps2 = 0.014;
    r.sim.gyro_bias_rad_s = 0.005;
    r.sim.accel_bias_mps2 = 0.05;
    r.sim.sensor_delay_s = 0.005;
  }
  return r;
}

// The truth after one control step of an attitude run.
struct AttitudeSample {
  dynamics::AerialState<double> x;      // the aerial model's state at the step's end
  dynamics::AerialInput<double> u;      // the commands held over the step
  Vec2<double> tilt_rate_rad_s;         // the servos' rates at the step's end
  double voltage_v = 0;
};

// The attitude-mode command from the attitude the loops see (with the estimator: its
// estimate as of the last step).
using AttitudeCommand = std::function<AttitudeFeedForward(const Vec4<double>& q_WB)>;

// The attitude and rate loops alone, from rest at attitude q0 at p0 for duration_s;
// `observe` sees the truth after every step.
void FlyAttitude(const Loop& loop, const Vec3<double>& p0, const Vec4<double>& q0, const AttitudeCommand& command,
                 double duration_s, const std::function<void(const AttitudeSample&)>& observe) {
  const robot::Robot robot = WithImu(loop.imu);
  dynamics::AerialParams<double> p = dynamics::AerialParamsFromRobot(robot);
  const double dt = 1.0 / robot.sim.control_rate_hz;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  if (loop.feedback == Feedback::kEstimator) {
    ASSERT_TRUE(loop.plant == Plant::kFull && loop.rate == RateLoop::kMomentum) << "the simulator's onboard";
    ASSERT_TRUE(robot.sim.estimator_in_loop);
    const ProfileTerrain ground = FlatTerrain();
    InitialState init;
    init.mode = Mode::kAir;
    init.p_WB = p0;
    init.q_WB = q0;
    Simulator sim(robot, ground, init, loop.seed);
    Reference ref;
    ref.locomotion = Locomotion::kAir;
    ref.air.attitude_mode = true;
    for (int k = 0; k < steps; ++k) {
      ref.air.attitude = command(sim.navigation().q_WB);
      sim.Step(ref);
      ASSERT_TRUE(sim.airborne() && !sim.crashed()) << "at " << sim.time_s() << " s";
      AttitudeSample s{sim.AirState(), {}, sim.ServoRates(), sim.battery_voltage_v()};
      s.u << sim.last_row().motor_cmd, sim.last_row().servo_cmd_rad;
      observe(s);
    }
    return;
  }
  if (loop.plant == Plant::kRigidBody) p.assembly_inertia_kg_m2 = p.rotor.spin_inertia_kg_m2 = 0;
  AerialController controller(AerialControllerParamsFromRobot(robot), dt);
  dynamics::AerialState<double> x = dynamics::HoverState(p, p0);
  x.segment<4>(AI::kQuaternion) = q0;
  const double voltage = robot.battery.nominal_voltage_v;
  Vec2<double> tilt_rate = Vec2<double>::Zero();
  for (int k = 0; k < steps; ++k) {
    NavigationEstimate est;
    est.p_W = x.segment<3>(AI::kPosition);
    est.v_W = x.segment<3>(AI::kVelocity);
    est.q_WB = x.segment<4>(AI::kQuaternion);
    est.w_B = x.segment<3>(AI::kRate);
    est.battery_v = voltage;
    if (loop.rate == RateLoop::kMomentum) SetActuatorReadings(p, x, tilt_rate, &est);
    const AttitudeFeedForward c = command(est.q_WB);
    const AerialCommand cmd = controller.UpdateAttitude(c.q_WB, c.thrust_n, c.w_B, est);
    dynamics::AerialInput<double> u;
    u << cmd.motor_cmd, cmd.tilt_cmd_rad;
    x = dynamics::AerialStep(p, x, u, voltage, dt, &tilt_rate);
    observe(AttitudeSample{x, u, tilt_rate, voltage});
  }
}

double HoverThrust() {
  const dynamics::AerialParams<double> p = dynamics::AerialParamsFromRobot(DefaultRobot());
  return p.mass_kg * p.gravity_mps2;
}

// A constant attitude-mode command: q_d with the hover thrust.
AttitudeCommand Hold(const Vec4<double>& q_d) {
  return [q_d](const Vec4<double>&) { return AttitudeFeedForward{q_d, HoverThrust(), Vec3<double>::Zero()}; };
}

// An attitude step of one Euler angle, attitude and rate loops only, in the air.
struct StepResponse {
  double overshoot_fraction = 0;
  double settle_time_s = 0;     // last time the error left the 5 % band
  double late_amplitude_rad = 0;  // largest |error| over the last second
  // Largest torque a tilt servo applies between command steps: driving (with its rate)
  // and braking (against it).
  double max_driving_torque_n_m = 0, max_braking_torque_n_m = 0;
};

StepResponse AttitudeStep(int axis, double step, const Loop& loop, double duration_s = 3.0) {
  const dynamics::AerialParams<double> p = dynamics::AerialParamsFromRobot(DefaultRobot());
  const double dt = 1.0 / DefaultRobot().sim.control_rate_hz;
  Vec3<double> ypr_d(0, 0, 0);
  ypr_d[2 - axis] = step;  // axis 0 roll, 1 pitch, 2 yaw
  const Vec4<double> q_d = dynamics::QuaternionFromYawPitchRoll(ypr_d[0], ypr_d[1], ypr_d[2]);
  StepResponse out;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  int k = 0;
  FlyAttitude(loop, Vec3<double>(0, 0, 10), Vec4<double>(1, 0, 0, 0), Hold(q_d), duration_s,
              [&](const AttitudeSample& s) {
                const Vec2<double> servo_torque = dynamics::AerialServoTorque(p, s.x, s.u, s.voltage_v);
                for (int i = 0; i < 2; ++i) {
                  double& worst = servo_torque[i] * s.tilt_rate_rad_s[i] > 0 ? out.max_driving_torque_n_m
                                                                             : out.max_braking_torque_n_m;
                  worst = std::max(worst, std::abs(servo_torque[i]));
                }
                const Vec3<double> ypr = dynamics::YawPitchRollFromQuaternion(s.x.segment<4>(AI::kQuaternion));
                const double angle = ypr[2 - axis];
                out.overshoot_fraction = std::max(out.overshoot_fraction, (angle - step) / step);
                ++k;
                if (std::abs(angle - step) > 0.05 * step) out.settle_time_s = k * dt;
                if (k > steps - static_cast<int>(1.0 / dt)) {
                  out.late_amplitude_rad = std::max(out.late_amplitude_rad, std::abs(angle - step));
                }
              });
  return out;
}

TEST(AerialControl, ThirtyDegreeAttitudeStepsSettleWithin1sUnder20PercentOvershoot) {
  const char* names[] = {"roll", "pitch", "yaw"};
  for (int axis = 0; axis < 3; ++axis) {
    const StepResponse rigid = AttitudeStep(axis, 30 * kDeg, kIdeal);
    const StepResponse r = AttitudeStep(axis, 30 * kDeg, Estimated(Imu::kRobotFile));
    std::cout << names[axis] << ": 30 degree step settles (5 % band) in " << r.settle_time_s << " s, overshoot "
              << 100 * r.overshoot_fraction << " % (rigid body, truth: " << rigid.settle_time_s << " s, "
              << 100 * rigid.overshoot_fraction << " %); tilt servos drive with up to " << r.max_driving_torque_n_m
              << " N m, brake with up to " << r.max_braking_torque_n_m << " N m\n";
    EXPECT_LT(r.settle_time_s, 1.0) << names[axis];
    EXPECT_LT(r.overshoot_fraction, 0.20) << names[axis];
    // The servos' driving load in the air stays a small share of their stall torque, so on
    // their torque-speed curve they turn at nearly the no-load speed (the rate limit), and
    // their braking (the position loop's deceleration) is well inside the stall torque.
    EXPECT_LT(r.max_driving_torque_n_m, 0.03 * DefaultRobot().servos.torque_limit_n_m) << names[axis];
    EXPECT_LT(r.max_braking_torque_n_m, 0.2 * DefaultRobot().servos.torque_limit_n_m) << names[axis];
    for (unsigned seed : {1u, 2u, 3u}) {
      const StepResponse noisy = AttitudeStep(axis, 30 * kDeg, Estimated(Imu::kIcm20608, seed));
      std::cout << "  with the ICM20608's noise, bias and delay, seed " << seed << ": " << noisy.settle_time_s
                << " s, overshoot " << 100 * noisy.overshoot_fraction << " %\n";
      EXPECT_LT(noisy.settle_time_s, 1.0) << names[axis] << ", seed " << seed;
      EXPECT_LT(noisy.overshoot_fraction, 0.20) << names[axis] << ", seed " << seed;
    }
  }
}

// The servos' reaction on the body puts a pair of zeros on the imaginary axis into the
// tilt-to-pitch path, at sqrt(|H| F / I_a) = 30 rad/s: above it the reaction outweighs the
// thrust's torque and turns its sign. A body-rate loop whose crossover lies near it (the
// pitch-rate loop's is about 20 rad/s) rings there and never settles; the momentum loop
// does not see the reaction at all. The body-rate loop runs on the truth (the onboard
// always passes the servo and ESC readings to the momentum loop).
TEST(AerialControl, ServoReactionMakesTheBodyRateLoopRingTheMomentumLoopSettles) {
  const StepResponse body = AttitudeStep(1, 5 * kDeg, Loop{Plant::kFull, RateLoop::kBodyRate}, 4.0);
  const StepResponse momentum = AttitudeStep(1, 5 * kDeg, Estimated(Imu::kRobotFile), 4.0);
  const StepResponse rigid = AttitudeStep(1, 5 * kDeg, kIdeal, 4.0);
  std::cout << "5 degree pitch step, error over 3-4 s: body-rate loop (truth) " << body.late_amplitude_rad / kDeg
            << " deg, momentum loop (estimator) " << momentum.late_amplitude_rad / kDeg
            << " deg (rigid body, body-rate loop, truth " << rigid.late_amplitude_rad / kDeg << " deg)\n";
  EXPECT_GT(body.late_amplitude_rad, 2 * kDeg);
  EXPECT_LT(momentum.late_amplitude_rad, 0.05 * kDeg);
}
TEST(AerialControl, AttitudeLawPointsBackTowardsTheReference) {
  AerialController controller(AerialControllerParamsFromRobot(DefaultRobot()), 0.0025);
  const Vec4<double> q_d(1, 0, 0, 0);
  // 170 degrees of roll: the command turns back the short way (negative roll rate).
  const Vec4<double> q = dynamics::QuaternionFromYawPitchRoll(0, 0, 170 * kDeg);
  const Vec3<double> w = controller.AttitudeLaw(q_d, q);
  EXPECT_LT(w[0], 0);
  EXPECT_NEAR(w[1], 0, 1e-9);
  // The same attitude written as -q gives the same command (double cover).
  EXPECT_LT((controller.AttitudeLaw(q_d, -q) - w).norm(), 1e-9);
  // Linear in the angle: phi / sin(phi / 2) eps = phi n.
  const Vec4<double> small = dynamics::QuaternionFromYawPitchRoll(0, 0, 10 * kDeg);
  EXPECT_NEAR(controller.AttitudeLaw(q_d, small)[0], -DefaultRobot().control.aerial.attitude_p_1_s[0] * 10 * kDeg, 1e-9);
}

// The attitude law as the paper prints it (NOTES.md item 5): the gain times the vector
// part eps of the measured attitude q, where eps_e of q_e = q_d^* q is meant; the order
// of q_e and the sign are capsule's, so that eps against eps_e is the only difference.
Vec3<double> PrintedAttitudeLaw(const Vec4<double>& q_d, const Vec4<double>& q) {
  Vec4<double> q_e = dynamics::QuaternionProduct<double>(dynamics::QuaternionConjugate<double>(q_d), q);
  const double sign = q_e[0] < 0 ? -1 : 1;
  if (q_e[0] < 0) q_e = -q_e;
  const double s = q_e.tail<3>().norm();
  const double phi = 2 * std::atan2(s, q_e[0]);
  const double scale = s > 1e-9 ? phi / std::sin(phi / 2) : 2.0;
  return -FromArrayForTest(DefaultRobot().control.aerial.attitude_p_1_s).cwiseProduct(sign * scale * Vec3<double>(q.tail<3>()));
}

// The angle of the rotation between two attitudes (rad).
double AngleBetween(const Vec4<double>& q_a, const Vec4<double>& q_b) {
  const Vec4<double> q_e = dynamics::QuaternionProduct<double>(dynamics::QuaternionConjugate<double>(q_a), q_b);
  return 2 * std::atan2(q_e.tail<3>().norm(), std::abs(q_e[0]));
}

// Angle between q_d and the attitude reached after 3 s of the attitude and rate loops
// from q0 (rad). With `printed_law` the rate loop is fed the printed law's command as its
// feed-forward, and its own law is given the current attitude as q_d (so it adds zero):
// on the truth only, where the attitude the loops see is the current one.
double AttitudeErrorAfter3s(const Vec4<double>& q_d, const Vec4<double>& q0, const Loop& loop, bool printed_law) {
  EXPECT_TRUE(!printed_law || loop.feedback == Feedback::kTruth);
  const AttitudeCommand printed = [&q_d](const Vec4<double>& q) {
    return AttitudeFeedForward{q, HoverThrust(), PrintedAttitudeLaw(q_d, q)};
  };
  Vec4<double> q = q0;
  double first_error = -1;
  FlyAttitude(loop, Vec3<double>(0, 0, 30), q0, printed_law ? printed : Hold(q_d), 3.0, [&](const AttitudeSample& s) {
    q = s.x.segment<4>(AI::kQuaternion);
    if (first_error < 0) first_error = AngleBetween(q_d, q);
  });
  EXPECT_GT(first_error, AngleBetween(q_d, q0) - 1 * kDeg);  // the run started from q0
  return AngleBetween(q_d, q);
}

TEST(AerialControl, ConvergesFromALargeAttitudeError) {
  // NOTES.md item 5: the sign and eps_e, checked by simulating from a large error: 150
  // degrees of roll away from a reference that is not the identity (with q_d = 1, eps and
  // eps_e are the same and the printed law would pass).
  const Vec4<double> q_d = dynamics::QuaternionFromYawPitchRoll(90 * kDeg, 20 * kDeg, 0);
  const Vec4<double> q0 = dynamics::QuaternionProduct<double>(
      q_d, dynamics::QuaternionFromYawPitchRoll(0.5, 0.3, 150 * kDeg));
  const double ideal = AttitudeErrorAfter3s(q_d, q0, kIdeal, /*printed_law=*/false);
  const double error = AttitudeErrorAfter3s(q_d, q0, Estimated(Imu::kRobotFile), /*printed_law=*/false);
  std::cout << "from 150 degrees off q_d (yaw 90, pitch 20 deg): " << error / kDeg
            << " deg after 3 s (rigid body, truth: " << ideal / kDeg << " deg)\n";
  EXPECT_LT(error, 2 * kDeg);
  EXPECT_LT(ideal, 2 * kDeg);
  for (unsigned seed : {1u, 2u, 3u}) {
    const double noisy = AttitudeErrorAfter3s(q_d, q0, Estimated(Imu::kIcm20608, seed), /*printed_law=*/false);
    std::cout << "  with the ICM20608's noise, bias and delay, seed " << seed << ": " << noisy / kDeg << " deg\n";
    EXPECT_LT(noisy, 2 * kDeg) << "seed " << seed;
  }
  // Deliberate-bug check: the printed law (eps for eps_e) does not reach this q_d.
  const double printed = AttitudeErrorAfter3s(q_d, q0, Loop{}, /*printed_law=*/true);
  const double printed_ideal = AttitudeErrorAfter3s(q_d, q0, kIdeal, /*printed_law=*/true);
  std::cout << "the printed law (eps for eps_e), truth: " << printed / kDeg << " deg after 3 s (rigid body "
            << printed_ideal / kDeg << " deg)\n";
  EXPECT_GT(printed, 10 * kDeg);
  EXPECT_GT(printed_ideal, 10 * kDeg);
  // With q_d the identity the two laws agree, which is why such a test cannot tell them apart.
  const Vec4<double> identity(1, 0, 0, 0), q = dynamics::QuaternionFromYawPitchRoll(0.5, 0.3, 1.0);
  AerialController controller(AerialControllerParamsFromRobot(DefaultRobot()), 0.0025);
  EXPECT_LT((PrintedAttitudeLaw(identity, q) - controller.AttitudeLaw(identity, q)).norm(), 1e-12);
}

// Forward speed error RMS over [t0, t1] of a wheel run.
struct WheelRun {
  double rms_error = 0;
  double max_pitch_rad = 0;
};

TEST(WheelControl, Tracks0p5MetresPerSecondOnFlatGroundAndOnA10DegreeIncline) {
  const ScenarioResult r = RunScenario("climb", DefaultRobot());
  EXPECT_TRUE(r.completed);
  double flat = -1, incline = -1;
  for (const auto& [k, v] : r.metrics) {
    if (k == "flat_speed_rmse_mps") flat = v;
    if (k == "incline_speed_rmse_mps") incline = v;
  }
  std::cout << "speed RMSE at 0.5 m/s: flat " << flat << " m/s, 10 degree incline " << incline << " m/s\n";
  EXPECT_GE(flat, 0);
  EXPECT_LT(flat, 0.05);
  EXPECT_GE(incline, 0);
  EXPECT_LT(incline, 0.05);
}

// The kick is a push: a pitch impulse on the body (Simulator::KickPitch) of 0.035 N m s,
// which throws it more than 10 degrees from where it rode. (Setting the pitch 10 degrees
// off at once would move the body without a rate the gyro could see: a test of the
// estimator's accelerometer correction, not of the balance.)
TEST(WheelControl, RecoversBalanceFromA10DegreePitchDisturbance) {
  for (double speed : {0.0, 0.5}) {
    const ProfileTerrain ground = FlatTerrain();
    Simulator sim(DefaultRobot(), ground, InitialState{});
    for (int k = 0; k < 2400; ++k) sim.Step(WheelRef(speed * std::min(1.0, sim.time_s())));
    const double settled_pitch = sim.Pitch();
    sim.KickPitch(0.035);
    double max_pitch = 0, max_deviation = 0, late_error = 0;
    for (int k = 0; k < 1600; ++k) {
      sim.Step(WheelRef(speed));
      max_pitch = std::max(max_pitch, std::abs(sim.Pitch()));
      max_deviation = std::max(max_deviation, std::abs(sim.Pitch() - settled_pitch));
      if (sim.time_s() > 6 + 2.0) late_error = std::max(late_error, std::abs(sim.Pitch() - settled_pitch));
    }
    std::cout << "pitch kick at " << speed << " m/s: " << max_deviation / kDeg << " deg off, max pitch "
              << max_pitch / kDeg << " deg, error 2 s later below " << late_error / kDeg << " deg\n";
    EXPECT_GT(max_deviation, 10 * kDeg) << "speed " << speed;
    EXPECT_LT(max_pitch, 25 * kDeg) << "speed " << speed;
    EXPECT_LT(late_error, 1 * kDeg) << "speed " << speed;
    EXPECT_NEAR(sim.ForwardSpeed(), speed, 0.05);
  }
}

TEST(WheelControl, TransitionBringsBothRotorsVerticalWithin3s) {
  const double cases[][2] = {{3.1, 3.1}, {1.5, -1.5}, {-3.0, 1.0}, {0.5, 0.4}, {-2.0, -2.2}, {0.05, 2.5}};
  for (const auto& c : cases) {
    const ProfileTerrain ground = FlatTerrain();
    InitialState init;
    init.mode = Mode::kTransition;
    init.servo_rad = Vec2<double>(c[0], c[1]);
    Simulator sim(DefaultRobot(), ground, init);
    Reference ref;
    ref.locomotion = Locomotion::kAir;
    ref.air.p_W = Vec3<double>(0, 0, 2);
    double reached = -1, max_pitch = 0;
    for (int k = 0; k < 1600 && sim.mode() == Mode::kTransition; ++k) {
      sim.Step(ref);
      max_pitch = std::max(max_pitch, std::abs(sim.Pitch()));
      const Vec2<double> a = sim.ServoAngles();
      const double worst = std::max(std::abs(sim.Pitch() + dynamics::WrapAngle(a[0])),
                                    std::abs(sim.Pitch() + dynamics::WrapAngle(a[1])));
      if (worst < 2 * kDeg && reached < 0) reached = sim.time_s();
      if (worst >= 2 * kDeg) reached = -1;
    }
    std::cout << "transition from wheel angles (" << c[0] << ", " << c[1] << ") rad: rotors within 2 deg at "
              << reached << " s, max pitch " << max_pitch / kDeg << " deg\n";
    EXPECT_GE(reached, 0) << c[0] << ", " << c[1];
    EXPECT_LT(reached, 3.0) << c[0] << ", " << c[1];
    EXPECT_LT(max_pitch, 35 * kDeg) << c[0] << ", " << c[1];
    EXPECT_EQ(sim.mode(), Mode::kTakeoff) << c[0] << ", " << c[1];
  }
}

}  // namespace
}  // namespace capsule::control
