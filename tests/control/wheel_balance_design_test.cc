// The balance cascade's gains designed from the wheel model (wheel_balance_design.h):
// the discrete model against the nonlinear wheel model, and the closed loop stable and
// without a mode that flips sign each period, for every COM height the robot check takes.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>
#include <cstdio>
#include <vector>

#include "capsule/control/params.h"
#include "capsule/control/wheel_balance_design.h"
#include "capsule/control/wheel_controller.h"
#include "capsule/robot/robot_file.h"
#include "support/default_robot.h"

namespace capsule::control {
namespace {

using WI = dynamics::WheelIndex;

robot::Robot WithComHeight(double com_height_m) {
  robot::Robot r = test_support::DefaultRobot();
  r.geometry.rotor_height_m = -com_height_m;
  return r;
}

// One period of the nonlinear model (RK4, 100 steps) from [z, v, delta', delta_dot] with u held.
Eigen::Vector4d NonlinearStep(const dynamics::WheelParams<double>& p, const Eigen::Vector4d& x0, double u, double dt_s) {
  dynamics::WheelState<double> x = dynamics::WheelState<double>::Zero();
  x[WI::kSpeed] = x0[1];
  const double rest = WheelBalanceSide(p) > 0 ? 0.0 : M_PI;  // delta' at the balance
  x[WI::kPitch] = x0[2] + rest - p.body_com_angle_rad;
  x[WI::kPitchRate] = x0[3];
  const dynamics::WheelInput<double> in(u, u);
  const dynamics::WheelEnvironment<double> env;
  double z = x0[0];
  const int n = 100;
  const double h = dt_s / n;
  auto f = [&](const dynamics::WheelState<double>& s) { return dynamics::WheelDerivative(p, s, in, env); };
  for (int i = 0; i < n; ++i) {
    const auto k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    const double v0 = x[WI::kSpeed];
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    z += 0.5 * h * (v0 + x[WI::kSpeed]);
  }
  return Eigen::Vector4d(z, x[WI::kSpeed], x[WI::kPitch] + p.body_com_angle_rad - rest, x[WI::kPitchRate]);
}

TEST(WheelBalanceDesign, TheDiscreteModelIsTheWheelModelsStepLinearised) {
  for (double com_height_m : {0.072, -0.03}) {  // above the axle and below it
  dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(WithComHeight(com_height_m));
  p.rolling_resistance = 0;  // tanh(v / 0.01 m/s) has no useful linearisation at rest; the design leaves it out
  const double dt = 1 / test_support::DefaultRobot().sim.control_rate_hz;
  const WheelBalanceModel m = DiscreteWheelBalanceModel(p, dt);
  // Small enough to stay within the servo's torque limits and the linear range.
  const double eps = 1e-5;
  for (int j = 0; j < 5; ++j) {
    Eigen::Vector4d x = Eigen::Vector4d::Zero();
    double u = 0;
    if (j < 4) x[j] = eps; else u = eps;
    const Eigen::Vector4d linear = m.a * x + m.b * u;
    const Eigen::Vector4d nonlinear = NonlinearStep(p, x, u, dt);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(linear[i], nonlinear[i], 1e-4 * eps + 1e-3 * std::abs(nonlinear[i]))
          << "COM " << com_height_m << ", state " << i << ", column " << j;
    }
  }
  }
}

// The largest |lambda| and the largest |lambda| with Re lambda < 0 (a mode that swings
// sign from one period to the next: the command's chatter at half the control rate).
struct Spectrum {
  double radius = 0;
  double alternating = 0;
};
Spectrum Measure(const std::vector<std::complex<double>>& ev) {
  Spectrum s;
  for (const auto& e : ev) {
    s.radius = std::max(s.radius, std::abs(e));
    if (e.real() < 0) s.alternating = std::max(s.alternating, std::abs(e));
  }
  return s;
}

// The robot check takes the COM from 5 mm to the wheel radius (0.14 m) from the axle.
TEST(WheelBalanceDesign, StableAndQuietAtTheControlRateForEveryAcceptedComHeight) {
  const robot::Robot base = test_support::DefaultRobot();
  const double dt = 1 / base.sim.control_rate_hz;
  std::vector<double> heights = {-0.139, -0.005, 0.005, 0.139};
  for (int cm = 1; cm <= 13; ++cm) {
    heights.push_back(0.01 * cm);
    heights.push_back(-0.01 * cm);
  }
  for (double h : heights) {
    const robot::Robot r = WithComHeight(h);
    ASSERT_NO_THROW(robot::Validate(r, "test")) << h;
    const dynamics::WheelParams<double> p = dynamics::WheelParamsFromRobot(r);
    const WheelBalanceGains g = DesignWheelBalanceGains(p, dt, WheelBalancePoles(r.control.terrestrial));
    const WheelBalanceModel m = DiscreteWheelBalanceModel(p, dt);
    for (int delay = 0; delay <= 1; ++delay) {  // 1: the sysid tests' 2.5 ms sensor delay
      const Spectrum s = Measure(WheelBalanceClosedLoopEigenvalues(m, dt, g, r.control.terrestrial.pitch_i, delay));
      std::printf("COM %+.3f m, delay %d: K_p %.2f K_d %.3f K_v %.3f K_vi %.3f, |lambda| max %.5f, alternating %.3f\n",
                  h, delay, g.pitch_p, g.pitch_d, g.velocity_gain_rad_per_mps, g.velocity_i_rad_per_m, s.radius,
                  s.alternating);
      EXPECT_LT(s.radius, 1.0) << "COM " << h << " delay " << delay;
      // Without a delay no mode alternates; with one period's delay the alternating mode
      // (measured 0.52 at 3 cm, 0.62 at 6 cm, 0.65 at 7.2 cm, 0.80 at 13.9 cm) still
      // loses a fifth of its size each period.
      EXPECT_LT(s.alternating, delay == 0 ? 0.01 : 0.85) << "COM " << h << " delay " << delay;
    }
  }
}

// The robot file's poles are those of the cascade tuned for the default robot (COM 6 cm):
// placed on it, they give that cascade's gains back (the poles are stated to 4 digits).
TEST(WheelBalanceDesign, TheDefaultRobotGetsTheGainsItsPolesCameFrom) {
  const robot::Robot& r = test_support::DefaultRobot();
  const WheelBalanceGains g = DesignWheelBalanceGains(dynamics::WheelParamsFromRobot(r), 1 / r.sim.control_rate_hz,
                                                      WheelBalancePoles(r.control.terrestrial));
  std::printf("default robot: K_p %.4f K_d %.4f K_v %.4f K_vi %.4f\n", g.pitch_p, g.pitch_d,
              g.velocity_gain_rad_per_mps, g.velocity_i_rad_per_m);
  EXPECT_NEAR(g.pitch_p, 38.0, 0.005 * 38.0);
  EXPECT_NEAR(g.pitch_d, 5.7, 0.005 * 5.7);
  EXPECT_NEAR(g.velocity_gain_rad_per_mps, 2.2, 0.005 * 2.2);
  EXPECT_NEAR(g.velocity_i_rad_per_m, 2.1, 0.005 * 2.1);
}

// On the axle the body's pitch and the rolling are one motion (M_eff r s + I_p delta is
// conserved): the check refuses it.
TEST(WheelBalanceDesign, TheRobotCheckRefusesACentreOfMassOnTheAxle) {
  try {
    robot::Validate(WithComHeight(0.002), "test");
    FAIL() << "accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("geometry.rotor_height_m"), std::string::npos) << e.what();
  }
}

TEST(WheelBalanceDesign, TheControllerUsesTheGainsOfItsRobot) {
  const robot::Robot r = WithComHeight(0.072);
  const double dt = 1 / r.sim.control_rate_hz;
  const WheelController c(WheelControllerParamsFromRobot(r), dt);
  const WheelBalanceGains g =
      DesignWheelBalanceGains(dynamics::WheelParamsFromRobot(r), dt, WheelBalancePoles(r.control.terrestrial));
  EXPECT_EQ(c.balance_gains().pitch_p, g.pitch_p);
  EXPECT_EQ(c.balance_gains().velocity_gain_rad_per_mps, g.velocity_gain_rad_per_mps);
  const WheelController d(WheelControllerParamsFromRobot(test_support::DefaultRobot()), dt);
  EXPECT_NE(d.balance_gains().velocity_gain_rad_per_mps, g.velocity_gain_rad_per_mps);
}

}  // namespace
}  // namespace capsule::control
