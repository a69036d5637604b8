// A cairo picture written as a PNG file atomically: cairo encodes it into memory, then
// formats::WriteFileAtomically writes the bytes (formats/output_file.h). The map
// pictures and the planner's plan pictures both draw with cairo; this is their one
// writer.
#pragma once

#include <string>

typedef struct _cairo_surface cairo_surface_t;

namespace capsule::maps {

// Throws formats::OutputError when cairo cannot encode the surface or the file cannot
// be written; the old file at `png_path`, if any, is then unchanged.
void WriteSurfacePng(cairo_surface_t* surface, const std::string& png_path);

}  // namespace capsule::maps
