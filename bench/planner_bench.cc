// planner_bench: the lattice reference planner on the shipped scenarios and a 200 m
// hills map (generated, seed 7): its time, nodes and memory, and the hybrid plan's
// energy against the best pure flight (take off at the start, fly, land at the goal).
// One core; wall times in s. The OMPL planner is not built yet (docs/planner.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "capsule/maps/map_file.h"
#include "capsule/maps/scenarios.h"
#include "capsule/planner/mission.h"
#include "capsule/robot/robot_file.h"

namespace {

struct Case {
  std::string map;
  std::vector<double> start, goal;
};

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void Run(const std::string& name, const capsule::maps::VoxelGrid& grid, const Case& c, double setup_s) {
  using namespace capsule;
  const auto t0 = std::chrono::steady_clock::now();
  const planner::MissionPlanner mp(grid, robot::LoadRobot(""), name);
  const double models_s = Seconds(t0) + setup_s;
  planner::MissionRequest req;
  req.start = c.start;
  req.goal = c.goal;
  req.lattice.air_stride = std::max(1, static_cast<int>(std::lround(0.2 / grid.resolution_m())));
  const planner::MissionResult r = mp.Run(req);
  std::printf("| %-14s | %8.2f | %8.3f | %8zu | %7.1f | %-7s | %8.1f | %8.1f | %13.2f |\n", name.c_str(), models_s,
              r.search.time_s, r.search.expanded, r.search.memory_bytes / (1024.0 * 1024.0),
              r.plan.status == planner::PlanStatus::kSolved ? "solved" : "no path", r.plan.total.energy_j,
              r.pure_flight_total ? r.pure_flight_total->energy_j : 0.0,
              r.pure_flight_total ? r.pure_flight_total->energy_j / r.plan.total.energy_j : 0.0);
  std::string modes;
  for (const auto& s : r.plan.segments) modes += std::string(modes.empty() ? "" : " ") + planner::ToString(s.mode);
  std::printf("|   modes: %s\n", modes.c_str());
}

}  // namespace

int main() {
  using namespace capsule;
  const std::string dir = std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/";
  const std::vector<Case> cases = {{"incline_cliff", {1, 2}, {15, 2}},
                                   {"wall", {5, 2}, {25, 2}},
                                   {"rough", {0.5, 2.2}, {3.5, 2.2}},
                                   {"building", {2, 8}, {10, 8}},
                                   {"canyon", {1, 8}, {39, 8}},
                                   {"hills_50", {5, 5}, {45, 45}}};
  std::printf("planner_bench: lattice reference, one core; models = ground model + distance field build\n");
  std::printf("| map            | models s | search s | expanded | mem MiB | status | hybrid J | flight J | flight/hybrid |\n");
  for (const Case& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const maps::LoadedMap m = maps::LoadMap(dir + c.map + ".bt");
    Run(c.map, m.grid, c, Seconds(t0));
  }
  maps::ScenarioOptions o;
  o.size_m = 200;
  o.seed = 7;
  const auto t0 = std::chrono::steady_clock::now();
  const maps::VoxelGrid hills = maps::MakeScenario("hills", o);
  Run("hills_200", hills, {"hills_200", {10, 10}, {190, 190}}, Seconds(t0));
  return 0;
}
