#include "capsule/maps/png_output.h"

#include <cairo.h>

#include "capsule/formats/output_file.h"

namespace capsule::maps {
namespace {

cairo_status_t AppendBytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

void WriteSurfacePng(cairo_surface_t* surface, const std::string& png_path) {
  std::string bytes;
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface, AppendBytes, &bytes);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw formats::OutputError("cannot draw picture '" + png_path + "': " + cairo_status_to_string(status));
  }
  formats::WriteFileAtomically(png_path, bytes);
}

}  // namespace capsule::maps
