#include "capsule/maps/render.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

namespace capsule::maps {
namespace {

struct Rgb {
  double r, g, b;
};

// Index by CellClass.
const std::array<Rgb, kCellClassCount> kClassColour{{
    {0.20, 0.72, 0.25},  // traversable
    {0.96, 0.58, 0.10},  // too steep
    {0.86, 0.14, 0.14},  // step
    {0.42, 0.30, 0.82},  // no clearance
    {0.45, 0.62, 0.72},  // unknown
}};
const Rgb kNoGround{0.22, 0.22, 0.22};
const Rgb kUnobserved{0.90, 0.90, 0.90};

const char* Label(CellClass c) {
  switch (c) {
    case CellClass::kTraversable: return "traversable";
    case CellClass::kTooSteep: return "too steep";
    case CellClass::kStep: return "step / drop";
    case CellClass::kNoClearance: return "no clearance / wall";
    case CellClass::kUnknown: return "unknown nearby";
  }
  return "?";
}

// The smallest 1, 2 or 5 times a power of ten that is at least `at_least`.
double NiceAtLeast(double at_least) {
  const double p = std::pow(10, std::floor(std::log10(at_least)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= at_least * (1 - 1e-9)) return m * p;
  }
  return 10 * p;
}

std::string Format(double v) {
  if (std::abs(v) < 1e-9) v = 0;  // no "-0"
  char buf[32];
  if (std::abs(v - std::round(v)) < 1e-6) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.2g", v);
  }
  return buf;
}

}  // namespace

void RenderGroundPng(const GroundModel& ground, const std::string& png_path, const RenderOptions& options) {
  const int nx = ground.nx(), ny = ground.ny();
  const double r = ground.resolution_m();

  // Pick the drawn surface of every column.
  std::vector<std::int64_t> pick(static_cast<std::size_t>(nx) * ny, -1);
  double h_min = std::numeric_limits<double>::infinity(), h_max = -h_min;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int count = ground.SurfaceCount(i, j);
      const std::uint32_t first = ground.FirstSurface(i, j).value;
      for (int s = count - 1; s >= 0; --s) {
        const double h = ground.surface({first + static_cast<std::uint32_t>(s)}).height_m;
        if (options.below_m && h > *options.below_m + 1e-9) continue;
        pick[static_cast<std::size_t>(j) * nx + i] = first + s;
        h_min = std::min(h_min, h);
        h_max = std::max(h_max, h);
        break;
      }
    }
  }
  const double h_span = h_max > h_min ? h_max - h_min : 1.0;

  // The map raster, one pixel a column, y up.
  cairo_surface_t* raster = cairo_image_surface_create(CAIRO_FORMAT_RGB24, nx, ny);
  const int stride = cairo_image_surface_get_stride(raster);
  unsigned char* data = cairo_image_surface_get_data(raster);
  for (int j = 0; j < ny; ++j) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::size_t>(ny - 1 - j) * stride);
    for (int i = 0; i < nx; ++i) {
      const std::int64_t s = pick[static_cast<std::size_t>(j) * nx + i];
      Rgb c;
      if (s >= 0) {
        const Surface& surf = ground.surface({static_cast<std::uint32_t>(s)});
        const double shade = 0.45 + 0.55 * (surf.height_m - h_min) / h_span;
        const Rgb base = kClassColour[static_cast<int>(surf.cell_class)];
        c = {base.r * shade, base.g * shade, base.b * shade};
      } else {
        c = ground.ColumnKnown(i, j) ? kNoGround : kUnobserved;
      }
      row[i] = (static_cast<std::uint32_t>(c.r * 255) << 16) | (static_cast<std::uint32_t>(c.g * 255) << 8) |
               static_cast<std::uint32_t>(c.b * 255);
    }
  }
  cairo_surface_mark_dirty(raster);

  const double scale = std::min(static_cast<double>(options.max_map_pixels) / std::max(nx, ny),
                                std::max(1.0, 700.0 / std::max(nx, ny)));
  const int map_w = static_cast<int>(std::ceil(nx * scale)), map_h = static_cast<int>(std::ceil(ny * scale));
  const int left = 70, top = 50, bottom = 60, legend_w = 230;
  const int width = left + map_w + 20 + legend_w, height = top + std::max(map_h, 330) + bottom;
  cairo_surface_t* canvas = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(canvas);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  // Map.
  cairo_save(cr);
  cairo_translate(cr, left, top);
  cairo_scale(cr, scale, scale);
  cairo_set_source_surface(cr, raster, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), scale >= 1 ? CAIRO_FILTER_NEAREST : CAIRO_FILTER_GOOD);
  cairo_rectangle(cr, 0, 0, nx, ny);
  cairo_fill(cr);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, left + 0.5, top + 0.5, map_w, map_h);
  cairo_stroke(cr);

  // Axes in metres: x along the bottom, y along the left.
  const double x0 = ground.ColumnX(0) - r / 2, y0 = ground.ColumnY(0) - r / 2;
  const double x1 = x0 + nx * r, y1 = y0 + ny * r;
  const double px_per_m = scale / r;
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 12);
  cairo_text_extents_t ext;
  const double tick = NiceAtLeast(70.0 / px_per_m);  // ticks at least 70 px apart
  for (double x = std::ceil(x0 / tick) * tick; x <= x1 + 1e-9; x += tick) {
    const double px = left + (x - x0) * px_per_m;
    cairo_move_to(cr, px, top + map_h);
    cairo_line_to(cr, px, top + map_h + 6);
    cairo_stroke(cr);
    const std::string t = Format(x);
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, px - ext.width / 2, top + map_h + 20);
    cairo_show_text(cr, t.c_str());
  }
  for (double y = std::ceil(y0 / tick) * tick; y <= y1 + 1e-9; y += tick) {
    const double py = top + map_h - (y - y0) * px_per_m;
    cairo_move_to(cr, left - 6, py);
    cairo_line_to(cr, left, py);
    cairo_stroke(cr);
    const std::string t = Format(y);
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, left - 10 - ext.width, py + ext.height / 2);
    cairo_show_text(cr, t.c_str());
  }
  cairo_move_to(cr, left + map_w / 2.0 - 20, top + map_h + 40);
  cairo_show_text(cr, "x [m]");
  cairo_save(cr);
  cairo_move_to(cr, 18, top + map_h / 2.0 + 15);
  cairo_rotate(cr, -M_PI / 2);
  cairo_show_text(cr, "y [m]");
  cairo_restore(cr);

  // Title.
  cairo_set_font_size(cr, 15);
  std::string title = options.title;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%sresolution %.3g m, %d x %d columns%s", title.empty() ? "" : "  ", r, nx, ny,
                options.below_m ? ", surfaces below the cut" : "");
  title += buf;
  cairo_move_to(cr, left, 30);
  cairo_show_text(cr, title.c_str());

  // Legend.
  const double lx = left + map_w + 20;
  double ly = top + 10;
  cairo_set_font_size(cr, 13);
  auto entry = [&](const Rgb& c, const char* text) {
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_rectangle(cr, lx, ly - 11, 16, 14);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, lx + 24, ly);
    cairo_show_text(cr, text);
    ly += 22;
  };
  for (int c = 0; c < kCellClassCount; ++c) entry(kClassColour[c], Label(static_cast<CellClass>(c)));
  entry(kNoGround, "no surface (wall, void)");
  entry(kUnobserved, "not observed");
  ly += 8;
  cairo_set_source_rgb(cr, 0, 0, 0);
  std::snprintf(buf, sizeof buf, "shade: height %.2f .. %.2f m", std::isfinite(h_min) ? h_min : 0.0,
                std::isfinite(h_max) ? h_max : 0.0);
  cairo_move_to(cr, lx, ly);
  cairo_show_text(cr, buf);
  ly += 14;
  for (int k = 0; k < 100; ++k) {
    const double shade = 0.45 + 0.55 * k / 99.0;
    const Rgb b = kClassColour[0];
    cairo_set_source_rgb(cr, b.r * shade, b.g * shade, b.b * shade);
    cairo_rectangle(cr, lx + 1.8 * k, ly, 2, 12);
    cairo_fill(cr);
  }
  ly += 34;
  // Scale bar.
  // Scale bar: the longest 1/2/5 x 10^n metres that fits the legend column.
  double bar_m = NiceAtLeast(0.5 * (legend_w - 20) / px_per_m);
  if (bar_m * px_per_m > legend_w - 20) bar_m = NiceAtLeast(0.2 * (legend_w - 20) / px_per_m);
  const double bar_px = bar_m * px_per_m;
  const double bar_shown_m = bar_m;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, lx, ly);
  cairo_line_to(cr, lx + bar_px, ly);
  cairo_stroke(cr);
  cairo_set_line_width(cr, 1);
  std::snprintf(buf, sizeof buf, "%s m", Format(bar_shown_m).c_str());
  cairo_move_to(cr, lx, ly + 18);
  cairo_show_text(cr, buf);

  cairo_destroy(cr);
  const cairo_status_t status = cairo_surface_write_to_png(canvas, png_path.c_str());
  cairo_surface_destroy(canvas);
  cairo_surface_destroy(raster);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("cannot write picture '" + png_path + "': " + cairo_status_to_string(status));
  }
}

}  // namespace capsule::maps
