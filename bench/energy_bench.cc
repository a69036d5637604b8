// Energy of the missions with a flight, side by side: each segment as the plan prices it
// (planner cost model), as the optimizer predicts it (ocp) and as the closed-loop
// simulation spends it (battery), and the whole mission. `capsule mission` prints the
// same table for one mission; this runs every shipped scenario that flies.
// Usage: energy_bench [--quick] [--summary FILE]
//   --quick: the default mission only;
//   --summary FILE appends the headline rows for bench/run's combined table,
//   area<TAB>quantity<TAB>value<TAB>unit<TAB>target: the largest plan/simulated gap over
//   the whole missions, the largest take-off, air and landing plan/optimizer gap.
// A plan made with a calibration factor (planning.air_power_factor != 1) is priced again
// with the default robot file (factor 1), which the optimizer and the simulator fly.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "capsule/mission/mission.h"
#include "capsule/planner/cost_model.h"
#include "capsule/planner/plan.h"
#include "capsule/robot/robot_file.h"

namespace {

namespace fs = std::filesystem;
using capsule::formats::Mode;

struct Scenario {
  std::string name, map;
  std::vector<double> start, goal;
  std::vector<std::string> sets;  // robot file overrides of the plan's robot
};

std::vector<Scenario> FlyingScenarios(bool quick) {
  std::vector<Scenario> s = {{"incline_cliff", "incline_cliff", {1, 2}, {15, 2}, {}}};
  if (quick) return s;
  s.push_back({"building", "building", {2, 8}, {10, 8}, {}});
  s.push_back({"canyon", "canyon", {1, 8}, {39, 8}, {}});
  s.push_back({"wall over (factor 0.04)", "wall", {5, 2}, {25, 2}, {"planning.air_power_factor=0.04"}});
  return s;
}

double Percent(double a, double b) { return b != 0 ? 100 * (a / b - 1) : 0; }

// The largest |gap| seen, with the scenario and segment it was seen on.
struct Worst {
  double percent = 0;
  std::string where;
  void See(double p, const std::string& at) {
    if (std::abs(p) > std::abs(percent)) percent = p, where = at;
  }
};

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string summary;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--summary") == 0 && i + 1 < argc) {
      summary = argv[++i];
    } else if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else {
      std::fprintf(stderr, "energy_bench: unknown argument '%s' (usage: energy_bench [--quick] [--summary FILE])\n",
                   argv[i]);
      return 2;
    }
  }
  const capsule::robot::Robot physics = capsule::robot::LoadRobot("");
  const capsule::planner::CostModel physics_model(physics);
  const fs::path out = fs::temp_directory_path() / "capsule_energy_bench";
  Worst whole, flight;
  std::printf("Energy per segment (J): plan (cost model) / optimizer (ocp) / simulated (battery), default robot, seed 1\n");
  std::printf("%-24s %-12s %9s %10s %10s %15s %15s\n", "scenario", "segment", "plan", "optimizer", "simulated",
              "plan/optimizer", "plan/simulated");
  for (const Scenario& sc : FlyingScenarios(quick)) {
    capsule::mission::MissionConfig c;
    c.map_path = std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + sc.map + ".bt";
    c.start = sc.start;
    c.goal = sc.goal;
    c.out_dir = (out / sc.map).string();
    c.write_report = false;
    c.compare_pure_rolling = false;
    const capsule::mission::MissionOutcome o = capsule::mission::RunMission(capsule::robot::LoadRobot("", sc.sets), c);
    if (o.status != capsule::mission::MissionStatus::kCompleted || !o.plan || !o.refine || !o.run) {
      std::printf("%-24s %s: %s\n", sc.name.c_str(), capsule::mission::ToString(o.status), o.message.c_str());
      continue;
    }
    capsule::formats::Plan plan = o.plan->plan;
    if (!sc.sets.empty()) capsule::planner::PriceSegments(physics_model, &plan);
    const auto& traj = o.refine->trajectory.segments;
    double plan_total = 0, pred_total = 0;
    for (size_t i = 0; i < plan.segments.size() && i < traj.size() && i < o.run->segments.size(); ++i) {
      const double p = plan.segments[i].energy_j, pred = traj[i].predicted_energy_j, sim = o.run->segments[i].energy_j;
      plan_total += p;
      pred_total += pred;
      const std::string seg = std::to_string(i) + " " + capsule::formats::ToString(plan.segments[i].mode);
      std::printf("%-24s %-12s %9.1f %10.1f %10.1f %13.1f %% %13.1f %%\n", sc.name.c_str(), seg.c_str(), p, pred, sim,
                  Percent(p, pred), Percent(p, sim));
      if (plan.segments[i].mode != Mode::kWheel) flight.See(Percent(p, pred), sc.name + " " + seg);
    }
    const double sim_total = o.SimulatedEnergyJ();
    std::printf("%-24s %-12s %9.1f %10.1f %10.1f %13.1f %% %13.1f %%\n", sc.name.c_str(), "whole", plan_total,
                pred_total, sim_total, Percent(plan_total, pred_total), Percent(plan_total, sim_total));
    whole.See(Percent(plan_total, sim_total), sc.name);
  }
  fs::remove_all(out);
  std::printf("largest gaps: whole mission plan/simulated %+.1f %% (%s); flight segment plan/optimizer %+.1f %% (%s)\n",
              whole.percent, whole.where.c_str(), flight.percent, flight.where.c_str());
  if (!summary.empty()) {
    std::FILE* f = std::fopen(summary.c_str(), "a");
    if (f == nullptr) {
      std::fprintf(stderr, "energy_bench: cannot append to %s\n", summary.c_str());
      return 1;
    }
    std::fprintf(f, "energy\tplan vs simulated, whole mission, largest (%s)\t%+.1f\t%%\t<= 5\n", whole.where.c_str(),
                 whole.percent);
    std::fprintf(f, "energy\tplan vs optimizer, flight segment, largest (%s)\t%+.1f\t%%\t<= 10\n", flight.where.c_str(),
                 flight.percent);
    std::fclose(f);
  }
  return 0;
}
