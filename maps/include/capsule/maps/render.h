// Top-down pictures of the ground model (PNG, cairo).
//
// Each column is drawn in the colour of the class of its highest surface (or of the
// highest surface at or below `below_m`), shaded by height: brightness
// 0.45 + 0.55 (h - h_min) / (h_max - h_min) over the drawn surfaces. Columns without a
// surface are dark grey ("no surface") when something in them was observed (a wall up
// to the ceiling, a drop into the void) and light grey when nothing was. With a legend,
// a scale bar, axes labelled in metres (x right, y up, map frame W) and a title.
#pragma once

#include <optional>
#include <string>

#include "capsule/maps/ground_model.h"

namespace capsule::maps {

struct RenderOptions {
  std::string title;                // drawn above the map
  std::optional<double> below_m;    // draw the highest surface at or below this z [m]
  int max_map_pixels = 1400;        // longest side of the map area [px]
};

// Writes the picture to `png_path`; throws std::runtime_error when cairo cannot.
void RenderGroundPng(const GroundModel& ground, const std::string& png_path, const RenderOptions& options);

}  // namespace capsule::maps
