// Simulation speed: how many times faster than real time the 400 Hz closed loop
// (controllers + RK4 plant) runs on one core, for each built-in scenario.
// Usage: sim_bench [repeats]   (default 5; the table reports the fastest repeat)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "capsule/control/scenarios.h"
#include "capsule/robot/robot_file.h"

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
  const capsule::robot::Robot robot = capsule::robot::LoadRobot("");
  std::printf("Closed-loop simulation speed (%s, %.0f Hz control, %d RK4 step(s) a period, fastest of %d)\n",
              robot.name.c_str(), robot.sim.control_rate_hz, robot.sim.substeps, repeats);
  std::printf("%-10s %12s %12s %14s %16s\n", "scenario", "sim_time_s", "wall_ms", "us_per_step", "x_real_time");
  double total_sim = 0, total_wall = 0;
  for (const auto& s : capsule::control::Scenarios()) {
    double best_ms = 1e300, sim_s = 0;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto result = capsule::control::RunScenario(s.name, robot);
      const auto t1 = std::chrono::steady_clock::now();
      best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
      sim_s = result.duration_s;
    }
    const double steps = sim_s * robot.sim.control_rate_hz;
    std::printf("%-10s %12.1f %12.2f %14.3f %16.0f\n", s.name.c_str(), sim_s, best_ms, 1e3 * best_ms / steps,
                sim_s / (best_ms / 1e3));
    total_sim += sim_s;
    total_wall += best_ms / 1e3;
  }
  std::printf("%-10s %12.1f %12.2f %14s %16.0f\n", "all", total_sim, total_wall * 1e3, "", total_sim / total_wall);
  return 0;
}
