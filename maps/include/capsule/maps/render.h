// Top-down pictures of the ground model (PNG, cairo).
//
// Each column is drawn in the colour of the class of its highest surface (or of the
// highest surface at or below `below_m`), shaded by height: brightness
// 0.45 + 0.55 (h - h_min) / (h_max - h_min) over the drawn surfaces. Columns without a
// surface are dark grey ("no surface") when something in them was observed (a wall up
// to the ceiling, a drop into the void) and light grey when nothing was. With a legend,
// a scale bar, axes labelled in metres (x right, y up, map frame W) and a title.
// With the conditioning's column marks (conditioning.h), columns that conditioning
// changed are drawn in their own colours instead, the drawn surface's own change first
// (DrawnMark): an inferred floor teal (the surface itself), a filled blind band
// yellow-green (right above it), else a closed hole (somewhere in the air above) pink;
// darker when the cell is not traversable.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capsule/maps/ground_model.h"

namespace capsule::maps {

struct RenderOptions {
  std::string title;                // drawn above the map
  std::optional<double> below_m;    // draw the highest surface at or below this z [m]
  int max_map_pixels = 1400;        // longest side of the map area [px]
  // ConditionedGrid::column_marks of the map the ground model was built from (or none).
  const std::vector<std::uint8_t>* column_marks = nullptr;
};

// The one mark of a column's ColumnMark bits that the picture draws (0: none): an
// inferred floor before a blind band before a closed hole. A column's marks do not say
// at what height conditioning changed it; a floor and a band lie at the bottom of the
// free space, a closed hole anywhere above (a scanner's blind core at 0.5 m, a gap
// between ray fans at 2 m), so a hole over an inferred floor must not hide the floor.
std::uint8_t DrawnMark(std::uint8_t marks);

// Writes the picture to `png_path` atomically; throws formats::OutputError when it cannot.
void RenderGroundPng(const GroundModel& ground, const std::string& png_path, const RenderOptions& options);

}  // namespace capsule::maps
