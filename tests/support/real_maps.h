// Real-style versions of the shipped scenario maps (tests only): each scenario scanned
// the way a mapping run would (maps/sensor_scan.h), with a lidar at 0.2 m and a forward
// depth camera carried along survey lanes that cover the map, then reloaded from the
// OctoMap bytes it produced.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "capsule/maps/map_file.h"
#include "capsule/maps/map_models.h"
#include "capsule/maps/sensor_scan.h"

namespace capsule::test_support {

struct RealScenario {
  std::string name;
  std::vector<std::vector<Eigen::Vector3d>> runs;  // NaN z: on the ground
  std::vector<double> start, goal;                 // the planner tests' mission
  double mount_height_m = 0.2;
  double pose_spacing_m = 0.5;
};

// Test names and failure messages show the scenario's name, not its bytes.
inline void PrintTo(const RealScenario& s, std::ostream* os) { *os << s.name; }

inline Eigen::Vector3d Ground(double x, double y) { return {x, y, std::numeric_limits<double>::quiet_NaN()}; }

// Back and forth along x at each y, from x0 to x1.
inline std::vector<Eigen::Vector3d> Lanes(double x0, double x1, const std::vector<double>& ys, double z = NAN) {
  std::vector<Eigen::Vector3d> run;
  bool forward = true;
  for (double y : ys) {
    run.emplace_back(forward ? x0 : x1, y, z);
    run.emplace_back(forward ? x1 : x0, y, z);
    forward = !forward;
  }
  return run;
}

inline std::vector<RealScenario> RealScenarios() {
  std::vector<RealScenario> s;
  // Upper level (start, incline, platform) and the low ground beyond the cliff, each
  // both ways.
  s.push_back({"incline_cliff",
               {Lanes(0.5, 10.7, {1, 2, 3, 3, 2, 1}), Lanes(11.3, 15.5, {3, 2, 1, 1, 2, 3})},
               {1, 2},
               {15, 2}});
  // West of the wall, through the gap, east of the wall.
  {
    std::vector<Eigen::Vector3d> run = Lanes(1, 13, {2, 6, 10, 14});
    run.push_back(Ground(1, 17.75));
    run.push_back(Ground(29, 17.75));
    for (const auto& p : Lanes(15, 29, {14, 10, 6, 2})) run.push_back(p);
    std::vector<Eigen::Vector3d> back(run.rbegin(), run.rend());
    s.push_back({"wall", {run, back}, {5, 2}, {25, 2}});
  }
  // 1 cm map with 2-3 cm and 8 cm tiles: a sensor 5 cm up, off the 8 cm field; lanes
  // along x beside the fields, and along y through the strips west and east of the 8 cm
  // field (the start's and the goal's), which the x lanes' forward camera never faces.
  s.push_back({"rough",
               {Lanes(0.2, 3.8, {0.15, 0.8, 1.5, 2.85, 2.85, 1.5, 0.8, 0.15}),
                {Ground(0.55, 0.15), Ground(0.55, 2.85), Ground(0.55, 0.15)},
                {Ground(3.45, 0.15), Ground(3.45, 2.85), Ground(3.45, 0.15)}},
               {0.5, 2.2},
               {3.5, 2.2},
               0.05,
               0.25});
  // Round the building and through its doors on the ground; lanes on the first floor
  // (the sensor 0.2 m above its 3.3 m top: carried up the stairs); two flights round it
  // and lanes over the roof.
  {
    const double z1 = 4.2, z2 = 7.3, first_floor = 3.5;
    s.push_back({"building",
                 {{Ground(1, 1), Ground(23, 1), Ground(23, 15), Ground(1, 15), Ground(1, 1)},
                  {Ground(2, 7.75), Ground(7, 7.75), Ground(7, 4), Ground(17, 4), Ground(17, 11), Ground(7, 11),
                   Ground(7, 7.75), Ground(12, 7.75), Ground(17, 5.75), Ground(22, 5.75)},
                  Lanes(6.7, 17.3, {3.8, 5.8, 7.8, 9.8, 11.8}, first_floor),
                  {{1, 1, z1}, {23, 1, z1}, {23, 15, z1}, {1, 15, z1}, {1, 1, z1}},
                  {{1, 1, z2}, {23, 1, z2}, {23, 15, z2}, {1, 15, z2}, {1, 1, z2}},
                  Lanes(7, 17, {4, 6.5, 9, 11.5}, z2)},
                 {2, 8},
                 {10, 8}});
  }
  // Along the winding channel, both ways; lanes every 2 m across the whole map on the
  // ground (on the plateaus, down into the channel where a lane crosses it).
  {
    std::vector<Eigen::Vector3d> run;
    for (double x = 0.5; x <= 39.5; x += 1.0) run.push_back(Ground(x, 8 + 3 * std::sin(2 * M_PI * x / 20)));
    std::vector<Eigen::Vector3d> back(run.rbegin(), run.rend());
    s.push_back({"canyon", {run, back, Lanes(0.5, 39.5, {1, 3, 5, 7, 9, 11, 13, 15})}, {1, 8}, {39, 8}});
  }
  s.push_back({"hills_50", {Lanes(1, 49, {2, 8, 14, 20, 26, 32, 38, 44, 49}), Lanes(1, 49, {47, 41, 35, 29, 23, 17, 11, 5, 1})},
               {5, 5},
               {45, 45},
               0.2,
               1.0});
  return s;
}

inline std::string ScenarioPath(const std::string& name) {
  return std::string(CAPSULE_SOURCE_DIR) + "/maps/scenarios/" + name + ".bt";
}

// The scenario scanned by a lidar at mount height and a forward depth camera (the
// camera decimated by 16 to keep the tests short), as OctoMap bytes.
inline maps::ScanResult ScanScenario(const RealScenario& s, const maps::MapModels& source) {
  maps::ScanOptions o;
  o.sensors = {maps::SensorKind::kLidar2d, maps::SensorKind::kDepth};
  o.runs = s.runs;
  o.mount_height_m = s.mount_height_m;
  o.pose_spacing_m = s.pose_spacing_m;
  o.depth_decimation = 16;
  return maps::ScanMap(source.grid, source.ground, o);
}

}  // namespace capsule::test_support
