// Checks of the power model that do not depend on its two calibrated constants
// (power.avionics_w and power.figure_of_merit, docs/dynamics.md "Power model"): each
// compares a difference of simulated closed-loop powers, in which the idle draw cancels,
// with what the physics alone predicts.
//
// Wheel mode, rolling steadily at v up a slope beta (delta_dot = 0, s_ddot = 0): the first
// Lagrange equation of wheel_model.h gives the servos' torque sum
//   tau = r M g (sin beta + C_rr cos beta)
// at relative speed v / r, so the power above idle is (power.h)
//   P - P_idle = M g v (sin beta + C_rr cos beta) / eta_gear + R tau^2 / (2 k_t^2).
// Hover: each rotor carries m g / 2, and momentum theory gives P - P_idle proportional
// to (m g)^1.5.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "capsule/control/scenarios.h"
#include "capsule/control/simulator.h"
#include "capsule/control/terrain.h"
#include "support/default_robot.h"
#include "support/units.h"

namespace capsule::control {
namespace {

using test_support::DefaultRobot;
using test_support::kDeg;

struct SteadyRoll {
  double power_w = 0;  // mean electrical power
  double speed_mps = 0;  // mean speed (the estimator's noise moves it by a few mm/s)
};

// A straight roll at speed_mps up a constant slope, averaged over 6-12 s (the speed ramps
// up over the first 2 s).
SteadyRoll SteadyRollAt(const robot::Robot& robot, double slope_rad, double speed_mps) {
  const double rise = std::tan(slope_rad);
  const ProfileTerrain ground({{-50.0, -50.0 * rise}, {50.0, 50.0 * rise}});
  Simulator sim(robot, ground, InitialState{});
  Reference ref;
  double energy_j = 0, distance_m = 0, time_s = 0;
  while (sim.time_s() < 12) {
    ref.forward_speed_mps = speed_mps * std::min(1.0, sim.time_s() / 2);
    sim.Step(ref);
    EXPECT_FALSE(sim.crashed()) << sim.crash_reason();
    if (sim.time_s() > 6) {
      energy_j += sim.last_row().power_w * sim.dt_s();
      distance_m += sim.ForwardSpeed() * sim.dt_s();
      time_s += sim.dt_s();
    }
  }
  SteadyRoll r{energy_j / time_s, distance_m / time_s};
  EXPECT_NEAR(r.speed_mps, speed_mps, 0.005 * speed_mps);
  return r;
}

// P - P_idle of the steady roll by the physics of the header (W).
double PhysicsRollPower(const robot::Robot& robot, double slope_rad, double speed_mps) {
  const double M = robot.body.mass_kg, g = robot::kGravity, r = robot.geometry.wheel_radius_m;
  const double c_rr = robot.wheels.rolling_resistance;
  const double force = M * g * (std::sin(slope_rad) + c_rr * std::cos(slope_rad));
  const double tau = r * force;
  const double k_t = robot.power.servo_torque_constant_n_m_per_a;
  return force * speed_mps / robot.power.servo_gear_efficiency +
         robot.power.servo_resistance_ohm * tau * tau / (2 * k_t * k_t);
}

struct SlopeCheck {
  double simulated_rise_w = 0;  // P(beta) - P(0), simulated
  double physics_rise_w = 0;    // the same by the header's physics
  bool agrees = false;          // within 1 %
};

// The slope check with `simulated` flown and `physics` predicting (the same robot, or one
// whose servos' gear efficiency is another number: the deliberate-bug check).
SlopeCheck SlopeRise(const robot::Robot& simulated, const robot::Robot& physics) {
  const double beta = 10 * kDeg, v = 0.3;
  SlopeCheck c;
  const SteadyRoll up = SteadyRollAt(simulated, beta, v), flat = SteadyRollAt(simulated, 0, v);
  c.simulated_rise_w = up.power_w - flat.power_w;
  c.physics_rise_w = PhysicsRollPower(physics, beta, up.speed_mps) - PhysicsRollPower(physics, 0, flat.speed_mps);
  c.agrees = std::abs(c.simulated_rise_w - c.physics_rise_w) < 0.01 * c.physics_rise_w;
  return c;
}

TEST(PowerChecks, ASlopeRaisesTheWheelPowerByMgvSinBetaOverTheGearEfficiency) {
  const robot::Robot& robot = DefaultRobot();
  const SlopeCheck c = SlopeRise(robot, robot);
  const double M = robot.body.mass_kg, g = robot::kGravity, v = 0.3, beta = 10 * kDeg;
  const double lift = M * g * v * std::sin(beta) / robot.power.servo_gear_efficiency;
  std::cout << "10 deg at 0.3 m/s: wheel power rises " << c.simulated_rise_w << " W simulated, " << c.physics_rise_w
            << " W by the physics, of which M g v sin(beta) / eta_gear = " << lift << " W (the rest: copper losses)\n";
  EXPECT_TRUE(c.agrees);
  EXPECT_GT(lift, 0.75 * c.physics_rise_w);
  // Deliberate-bug check: a power model that divided by 1 - eta instead of eta (here: the
  // simulated robot's efficiency replaced by 1 - eta) fails the same comparison.
  robot::Robot wrong = robot;
  wrong.power.servo_gear_efficiency = 1 - robot.power.servo_gear_efficiency;
  const SlopeCheck bug = SlopeRise(wrong, robot);
  std::cout << "with 1 - eta: " << bug.simulated_rise_w << " W against " << bug.physics_rise_w << " W\n";
  EXPECT_FALSE(bug.agrees);
}

TEST(PowerChecks, DoublingTheRollingResistanceChangesTheWheelPowerByThePhysicsShare) {
  const robot::Robot& robot = DefaultRobot();
  robot::Robot doubled = robot;
  doubled.wheels.rolling_resistance *= 2;
  const double v = 0.5;
  const SteadyRoll more = SteadyRollAt(doubled, 0, v), base = SteadyRollAt(robot, 0, v);
  const double simulated = more.power_w - base.power_w;
  const double physics = PhysicsRollPower(doubled, 0, more.speed_mps) - PhysicsRollPower(robot, 0, base.speed_mps);
  const double total = base.power_w;
  std::cout << "C_rr " << robot.wheels.rolling_resistance << " -> " << doubled.wheels.rolling_resistance
            << " at 0.5 m/s on flat ground: +" << simulated << " W simulated, +" << physics
            << " W by the physics (of " << total << " W in all)\n";
  EXPECT_NEAR(simulated, physics, 0.01 * physics);
}

double HoverRotorPower(const robot::Robot& robot) {
  const ScenarioResult r = RunScenario("hover", robot);
  EXPECT_FALSE(r.crashed);
  const ModeTotals& air = r.totals[static_cast<int>(formats::Mode::kAir)];
  const double idle = robot.power.avionics_w + 2 * robot.power.servo_idle_w;
  return air.energy_j / air.time_s - idle;
}

TEST(PowerChecks, HoverPowerScalesWithTheMassToThePower1p5) {
  const robot::Robot& robot = DefaultRobot();
  robot::Robot heavier = robot;
  heavier.body.mass_kg *= 1.3;
  const double ratio = HoverRotorPower(heavier) / HoverRotorPower(robot);
  std::cout << "hover rotor power, mass x 1.3: x " << ratio << " (1.3^1.5 = " << std::pow(1.3, 1.5) << ")\n";
  EXPECT_NEAR(ratio, std::pow(1.3, 1.5), 0.002 * ratio);
}

}  // namespace
}  // namespace capsule::control
