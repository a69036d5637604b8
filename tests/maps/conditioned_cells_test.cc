// The cells conditioning makes on a real-style map (tests/support/real_maps.h: the
// incline_cliff scenario scanned by a lidar at 0.2 m and a forward depth camera), as the
// ground model classifies them and as `capsule map render` draws them. The start area
// (x 0.5 .. 2.5 m, y 1 .. 3 m, flat at z 0) is traversable in every column, on the real
// floor (the depth camera's cleared ground rays bring its free space down to it) or on
// an inferred one; most of its columns also hold a hole closed in the air above, which
// the picture must not draw over the inferred floor that the cell stands on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "capsule/maps/conditioning.h"
#include "capsule/maps/ground_rules.h"
#include "capsule/maps/map_file.h"
#include "capsule/maps/map_models.h"
#include "capsule/maps/render.h"
#include "support/default_robot.h"
#include "support/real_maps.h"

namespace capsule::maps {
namespace {

TEST(ConditionedCells, InclineStartAreaIsTraversableAndDrawnAsItsFloor) {
  const test_support::RealScenario s = test_support::RealScenarios().front();
  ASSERT_EQ(s.name, "incline_cliff");
  robot::Robot robot = test_support::DefaultRobot();
  robot.maps.sensor_blind_band_m = s.mount_height_m;
  const GroundRules rules = FromRobot(robot);
  const MapModels original = BuildMapModels(LoadMap(test_support::ScenarioPath(s.name)).grid, rules);
  const ScanResult scan = test_support::ScanScenario(s, original);
  const MapModels real = BuildMapModels(LoadMapFromBytes(scan.bt_bytes, "incline_cliff scanned").grid, rules);
  const GroundModel& g = real.ground;
  const auto& marks = real.conditioning.column_marks;
  int columns = 0, traversable = 0, on_floor = 0, floor_mark = 0, band_mark = 0, hole_mark = 0, drawn_floor = 0;
  for (int j = 0; j < g.ny(); ++j) {
    for (int i = 0; i < g.nx(); ++i) {
      const double x = g.ColumnX(i), y = g.ColumnY(j);
      if (x < 0.5 || x > 2.5 || y < 1.0 || y > 3.0) continue;  // the start area, flat at z 0
      ++columns;
      const auto surfaces = g.SurfacesAt(x, y);
      if (surfaces.empty()) continue;
      const Surface& top = g.surface(surfaces.back());
      on_floor += std::abs(top.height_m) <= 0.05 + 1e-9;
      traversable += top.cell_class == CellClass::kTraversable;
      const std::uint8_t m = marks[static_cast<std::size_t>(j) * g.nx() + i];
      floor_mark += (m & kMarkInferredFloor) != 0;
      band_mark += (m & kMarkBlindBand) != 0;
      hole_mark += (m & kMarkClosedHole) != 0;
      if (m & kMarkInferredFloor) drawn_floor += DrawnMark(m) == kMarkInferredFloor;
    }
  }
  std::printf("start area: %d columns, top surface at z 0: %d, traversable %d; marked inferred floor %d, blind band "
              "%d, closed hole %d\n",
              columns, on_floor, traversable, floor_mark, band_mark, hole_mark);
  EXPECT_EQ(columns, 40 * 40);
  EXPECT_EQ(on_floor, columns);
  EXPECT_EQ(traversable, columns);
  EXPECT_GT(floor_mark, columns / 4);
  EXPECT_GT(hole_mark, columns / 4);
  // Every inferred floor is drawn as one, holes above it or not.
  EXPECT_EQ(drawn_floor, floor_mark);
  EXPECT_EQ(DrawnMark(kMarkInferredFloor | kMarkClosedHole), kMarkInferredFloor);
  EXPECT_EQ(DrawnMark(kMarkBlindBand | kMarkClosedHole), kMarkBlindBand);
  EXPECT_EQ(DrawnMark(kMarkClosedHole), kMarkClosedHole);
  EXPECT_EQ(DrawnMark(0), 0);
}

}  // namespace
}  // namespace capsule::maps
