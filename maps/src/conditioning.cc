#include "capsule/maps/conditioning.h"

#include <ctime>
#include <iomanip>
#include <sstream>

#include "conditioning_steps.h"

namespace capsule::maps {
namespace {

std::string RegionLine(const FloorRegion& g) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);
  s << g.columns << " columns, x " << g.min_xy_m[0] << " .. " << g.max_xy_m[0] << " m, y " << g.min_xy_m[1] << " .. "
    << g.max_xy_m[1] << " m, floor at z " << g.min_height_m;
  if (g.max_height_m > g.min_height_m) s << " .. " << g.max_height_m;
  s << " m, " << g.offset_m << " m below the lower boundary of the free space around it ("
    << (g.floor_samples > 0 ? "from " + std::to_string(g.floor_samples) + " observed floors beside it"
                            : std::string("nothing observed beside it"))
    << "); its lowest free voxels ";
  if (g.planar) {
    s << "on one plane (slope " << std::setprecision(1) << g.slope_deg << " deg)";
  } else {
    s << "on no one plane (RMS " << std::setprecision(3) << g.plane_rms_m << " m)";
  }
  return s.str();
}

}  // namespace

bool ConditioningReport::changed() const {
  return transformed || point_map || inflated_voxels > 0 || floor_columns > 0 || blind_band_voxels > 0 ||
         hole_voxels > 0 || tube_voxels > 0;
}

std::string ConditioningReport::Report() const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);
  s << "conditioning: floor " << ToString(rules.floor);
  if (rules.floor == FloorMode::kHeight) s << " " << rules.floor_height_m << " m";
  s << ", blind band " << rules.blind_band_m << " m, holes up to " << rules.max_hole_m
    << " m; unknown space: rolling " << ToString(unknown_roll) << ", flying " << ToString(unknown_fly) << " ("
    << seconds << " s)\n";
  if (transformed) {
    s << "  transform: p_W = " << rules.scale << " R(" << rules.rpy_deg[0] << ", " << rules.rpy_deg[1] << ", "
      << rules.rpy_deg[2] << " deg) p_map + (" << rules.translation_m[0] << ", " << rules.translation_m[1] << ", "
      << rules.translation_m[2] << ") m; grid " << grid_size[0] << " x " << grid_size[1] << " x " << grid_size[2]
      << "\n";
  }
  if (point_map) {
    s << "  point map: no free voxel in the map; " << inflated_voxels << " voxels added by inflating points by "
      << rules.inflate_m << " m, " << point_map_free_voxels
      << " unknown voxels above each column's lowest point made free\n";
  } else if (inflated_voxels > 0) {
    s << "  inflation: " << inflated_voxels << " voxels added growing occupied voxels by " << rules.inflate_m << " m\n";
  }
  s << "  floor: " << free_columns << " columns hold observed free space; " << observed_floor_columns
    << " stand on an observed floor, " << unsupported_columns << " have no support under it";
  if (slab_layers > 0) {
    s << " (" << slab_bottoms << " of their free runs over " << slab_layers
      << " flat unknown layer(s) wider than the hole size: unseen slabs)";
  }
  if (capped_bottoms > 0) {
    s << " (" << capped_bottoms << " free runs under an occupied voxel too low for the robot, given no floor)";
  }
  if (rules.floor == FloorMode::kNone || unsupported_columns == 0) {
    s << "; no floor added\n";
  } else {
    s << "; inferred floors under " << floor_columns << " columns in " << regions.size() << " region(s)";
    if (floor_layers_added > 0) s << " (" << floor_layers_added << " grid layers added below)";
    s << "\n";
    const std::size_t shown = std::min<std::size_t>(regions.size(), 5);
    for (std::size_t k = 0; k < shown; ++k) {
      if (rules.floor == FloorMode::kHeight) {
        s << "    " << regions[k].columns << " columns whose lowest free voxel lies at most the band above "
          << rules.floor_height_m << " m\n";
      } else {
        s << "    region " << k + 1 << ": " << RegionLine(regions[k]) << "\n";
      }
    }
    if (regions.size() > shown) {
      std::size_t rest = 0;
      for (std::size_t k = shown; k < regions.size(); ++k) rest += regions[k].columns;
      s << "    and " << regions.size() - shown << " smaller regions (" << rest << " columns)\n";
    }
  }
  s << "  blind band: " << blind_band_voxels << " unknown voxels made free in " << blind_band_columns
    << " columns between an observed floor and the free space at most " << rules.blind_band_m << " m above it\n";
  s << "  holes: ";
  if (rules.max_hole_m > 0) {
    s << holes_closed << " pockets inside observed free space closed (" << hole_voxels << " voxels); "
      << holes_too_large << " searches stopped at pockets larger than " << rules.max_hole_m << " m; " << tube_voxels
      << " voxels in tubes whose cross-section free space encloses within " << rules.max_hole_m << " m\n";
  } else {
    s << "off\n";
  }
  return s.str();
}

std::string ConditioningReport::Brief() const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);
  s << "conditioning ran: ";
  if (transformed) s << "transform; ";
  if (point_map) s << "point map (inflate " << rules.inflate_m << " m); ";
  s << "floor " << ToString(rules.floor) << ": " << free_columns << " columns with observed free space, "
    << observed_floor_columns << " on an observed floor, " << unsupported_columns << " unsupported, " << floor_columns
    << " got an inferred floor in " << regions.size() << " region(s); blind band " << rules.blind_band_m << " m: "
    << blind_band_columns << " columns; holes up to " << rules.max_hole_m << " m: " << holes_closed << " closed, "
    << tube_voxels << " tube voxels";
  return s.str();
}

ConditionedGrid ConditionMap(const GroundRules& rules, VoxelGrid* grid) {
  const std::clock_t c0 = std::clock();
  ConditionedGrid out;
  ConditioningReport& report = out.report;
  const ConditioningRules& c = rules.conditioning;
  report.rules = c;
  report.unknown_roll = rules.unknown_roll;
  report.unknown_fly = rules.unknown_fly;
  if (c.HasTransform()) {
    *grid = conditioning::TransformGrid(*grid, c);
    report.transformed = true;
  }
  if (conditioning::HasNoFreeVoxel(*grid)) {
    report.point_map = true;
    report.inflated_voxels = conditioning::Inflate(c.inflate_m, grid);
    report.point_map_free_voxels = conditioning::FreeAbovePoints(grid);
  } else if (c.inflate_m > 0) {
    report.inflated_voxels = conditioning::Inflate(c.inflate_m, grid);
  }
  out.column_marks.assign(static_cast<std::size_t>(grid->nx()) * grid->ny(), 0);
  conditioning::InferFloor(rules, grid, &out.column_marks, &report);
  if (out.column_marks.size() != static_cast<std::size_t>(grid->nx()) * grid->ny()) {
    out.column_marks.resize(static_cast<std::size_t>(grid->nx()) * grid->ny(), 0);
  }
  conditioning::CloseHoles(c.max_hole_m, grid, &out.column_marks, &report);
  conditioning::CloseTubes(c.max_hole_m, grid, &out.column_marks, &report);
  report.grid_size = grid->size();
  report.seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return out;
}

}  // namespace capsule::maps
