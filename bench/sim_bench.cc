// Simulation speed: how many times faster than real time the 400 Hz closed loop
// (controllers + RK4 plant) runs on one core, for each built-in scenario. Measured in the
// thread's CPU time, so that other work on the machine does not count against it.
// Usage: sim_bench [repeats] [--quick] [--summary FILE]
//   repeats: default 5 (--quick: 1); the table reports the fastest repeat;
//   --summary FILE appends the headline rows for bench/run's combined table,
//   area<TAB>quantity<TAB>value<TAB>unit<TAB>target: overall and slowest-scenario speed.
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "capsule/control/scenarios.h"
#include "capsule/robot/robot_file.h"

namespace {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  std::string summary;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--summary") == 0 && i + 1 < argc) {
      summary = argv[++i];
    } else if (std::strcmp(argv[i], "--quick") == 0) {
      repeats = 1;
    } else if (std::atoi(argv[i]) > 0) {
      repeats = std::atoi(argv[i]);
    } else {
      std::fprintf(stderr, "sim_bench: unknown argument '%s' (usage: sim_bench [repeats] [--quick] [--summary FILE])\n",
                   argv[i]);
      return 2;
    }
  }
  const capsule::robot::Robot robot = capsule::robot::LoadRobot("");
  std::printf("Closed-loop simulation speed (%s, %.0f Hz control, %d RK4 step(s) a period, fastest of %d)\n",
              robot.name.c_str(), robot.sim.control_rate_hz, robot.sim.substeps, repeats);
  std::printf("%-10s %12s %12s %14s %16s\n", "scenario", "sim_time_s", "cpu_ms", "us_per_step", "x_real_time");
  double total_sim = 0, total_cpu = 0, slowest = 1e300;
  std::string slowest_name;
  for (const auto& s : capsule::control::Scenarios()) {
    double best_ms = 1e300, sim_s = 0;
    for (int r = 0; r < repeats; ++r) {
      const double t0 = ThreadCpuSeconds();
      const auto result = capsule::control::RunScenario(s.name, robot);
      best_ms = std::min(best_ms, 1e3 * (ThreadCpuSeconds() - t0));
      sim_s = result.duration_s;
    }
    const double steps = sim_s * robot.sim.control_rate_hz;
    std::printf("%-10s %12.1f %12.2f %14.3f %16.0f\n", s.name.c_str(), sim_s, best_ms, 1e3 * best_ms / steps,
                sim_s / (best_ms / 1e3));
    total_sim += sim_s;
    total_cpu += best_ms / 1e3;
    if (sim_s / (best_ms / 1e3) < slowest) {
      slowest = sim_s / (best_ms / 1e3);
      slowest_name = s.name;
    }
  }
  std::printf("%-10s %12.1f %12.2f %14s %16.0f\n", "all", total_sim, total_cpu * 1e3, "", total_sim / total_cpu);
  if (!summary.empty()) {
    std::FILE* f = std::fopen(summary.c_str(), "a");
    if (f == nullptr) {
      std::fprintf(stderr, "sim_bench: cannot append to %s\n", summary.c_str());
      return 1;
    }
    std::fprintf(f, "sim\tclosed loop 400 Hz, all scenarios, one core\t%.0f\tx real time\t>= 2000\n",
                 total_sim / total_cpu);
    std::fprintf(f, "sim\tclosed loop 400 Hz, slowest scenario (%s)\t%.0f\tx real time\t>= 2000\n",
                 slowest_name.c_str(), slowest);
    std::fclose(f);
  }
  return 0;
}
