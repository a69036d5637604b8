#include "capsule/maps/render.h"

#include "capsule/formats/enum_names.h"
#include "capsule/maps/conditioning.h"
#include "capsule/maps/png_output.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

namespace capsule::maps {

std::uint8_t DrawnMark(std::uint8_t marks) {
  for (const ColumnMark m : {kMarkInferredFloor, kMarkBlindBand, kMarkClosedHole}) {
    if (marks & m) return m;
  }
  return 0;
}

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
// Conditioning's marks (conditioning.h), drawn by DrawnMark's priority.
const Rgb kInferredFloor{0.10, 0.70, 0.75};
const Rgb kBlindBand{0.78, 0.86, 0.20};
const Rgb kClosedHole{0.95, 0.45, 0.75};

// The colour of a conditioned column's cell, if conditioning marked it.
std::optional<Rgb> MarkColour(std::uint8_t marks) {
  switch (DrawnMark(marks)) {
    case kMarkInferredFloor: return kInferredFloor;
    case kMarkBlindBand: return kBlindBand;
    case kMarkClosedHole: return kClosedHole;
  }
  return std::nullopt;
}
const Rgb kUnobserved{0.90, 0.90, 0.90};

constexpr formats::EnumNames<CellClass, 5> kCellClassLabels{{
    {CellClass::kTraversable, "traversable"}, {CellClass::kTooSteep, "too steep"}, {CellClass::kStep, "step / drop"},
    {CellClass::kNoClearance, "no clearance / wall"}, {CellClass::kUnknown, "unknown nearby"}}};

const char* Label(CellClass c) { return formats::NameOf(kCellClassLabels, c, "?"); }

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

// The drawn surface of every column (-1: none) and the span of their heights.
struct Picked {
  std::vector<std::int64_t> surface;  // per column, row-major
  double h_min = std::numeric_limits<double>::infinity();
  double h_max = -std::numeric_limits<double>::infinity();
};

Picked PickSurfaces(const GroundModel& ground, const RenderOptions& options) {
  const int nx = ground.nx(), ny = ground.ny();
  Picked p;
  p.surface.assign(static_cast<std::size_t>(nx) * ny, -1);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int count = ground.SurfaceCount(i, j);
      const std::uint32_t first = ground.FirstSurface(i, j).value;
      for (int s = count - 1; s >= 0; --s) {
        const double h = ground.surface({first + static_cast<std::uint32_t>(s)}).height_m;
        if (options.below_m && h > *options.below_m + 1e-9) continue;
        p.surface[static_cast<std::size_t>(j) * nx + i] = first + s;
        p.h_min = std::min(p.h_min, h);
        p.h_max = std::max(p.h_max, h);
        break;
      }
    }
  }
  return p;
}

// The map raster, one pixel a column, y up.
cairo_surface_t* MapRaster(const GroundModel& ground, const Picked& picked, const RenderOptions& options) {
  const int nx = ground.nx(), ny = ground.ny();
  const double h_span = picked.h_max > picked.h_min ? picked.h_max - picked.h_min : 1.0;
  cairo_surface_t* raster = cairo_image_surface_create(CAIRO_FORMAT_RGB24, nx, ny);
  const int stride = cairo_image_surface_get_stride(raster);
  unsigned char* data = cairo_image_surface_get_data(raster);
  for (int j = 0; j < ny; ++j) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::size_t>(ny - 1 - j) * stride);
    for (int i = 0; i < nx; ++i) {
      const std::int64_t s = picked.surface[static_cast<std::size_t>(j) * nx + i];
      Rgb c;
      if (s >= 0) {
        const Surface& surf = ground.surface({static_cast<std::uint32_t>(s)});
        const double shade = 0.45 + 0.55 * (surf.height_m - picked.h_min) / h_span;
        Rgb base = kClassColour[static_cast<int>(surf.cell_class)];
        if (options.column_marks) {
          if (const auto mark = MarkColour((*options.column_marks)[static_cast<std::size_t>(j) * nx + i])) {
            const double dim = surf.cell_class == CellClass::kTraversable ? 1.0 : 0.5;
            base = {mark->r * dim, mark->g * dim, mark->b * dim};
          }
        }
        c = {base.r * shade, base.g * shade, base.b * shade};
      } else {
        c = ground.ColumnKnown(i, j) ? kNoGround : kUnobserved;
      }
      row[i] = (static_cast<std::uint32_t>(c.r * 255) << 16) | (static_cast<std::uint32_t>(c.g * 255) << 8) |
               static_cast<std::uint32_t>(c.b * 255);
    }
  }
  cairo_surface_mark_dirty(raster);
  return raster;
}

// Where the parts of the picture go, in pixels.
struct Layout {
  double scale = 1;  // pixels a column
  double px_per_m = 1;
  int map_w = 0, map_h = 0;
  int left = 70, top = 50, bottom = 60, legend_w = 230;
  int width = 0, height = 0;
};

Layout LayOut(const GroundModel& ground, const RenderOptions& options) {
  const int nx = ground.nx(), ny = ground.ny();
  Layout l{};
  l.scale = std::min(static_cast<double>(options.max_map_pixels) / std::max(nx, ny),
                     std::max(1.0, 700.0 / std::max(nx, ny)));
  l.px_per_m = l.scale / ground.resolution_m();
  l.map_w = static_cast<int>(std::ceil(nx * l.scale));
  l.map_h = static_cast<int>(std::ceil(ny * l.scale));
  l.width = l.left + l.map_w + 20 + l.legend_w;
  const bool marked = options.column_marks &&
                      std::any_of(options.column_marks->begin(), options.column_marks->end(),
                                  [](std::uint8_t m) { return m != 0; });
  l.height = l.top + std::max(l.map_h, marked ? 430 : 330) + l.bottom;
  return l;
}

void DrawMap(cairo_t* cr, cairo_surface_t* raster, const GroundModel& ground, const Layout& l) {
  cairo_save(cr);
  cairo_translate(cr, l.left, l.top);
  cairo_scale(cr, l.scale, l.scale);
  cairo_set_source_surface(cr, raster, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), l.scale >= 1 ? CAIRO_FILTER_NEAREST : CAIRO_FILTER_GOOD);
  cairo_rectangle(cr, 0, 0, ground.nx(), ground.ny());
  cairo_fill(cr);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, l.left + 0.5, l.top + 0.5, l.map_w, l.map_h);
  cairo_stroke(cr);
}

// Axes in metres: x along the bottom, y along the left.
void DrawAxes(cairo_t* cr, const GroundModel& ground, const Layout& l) {
  const double r = ground.resolution_m();
  const double x0 = ground.ColumnX(0) - r / 2, y0 = ground.ColumnY(0) - r / 2;
  const double x1 = x0 + ground.nx() * r, y1 = y0 + ground.ny() * r;
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 12);
  cairo_text_extents_t ext;
  const double tick = NiceAtLeast(70.0 / l.px_per_m);  // ticks at least 70 px apart
  for (double x = std::ceil(x0 / tick) * tick; x <= x1 + 1e-9; x += tick) {
    const double px = l.left + (x - x0) * l.px_per_m;
    cairo_move_to(cr, px, l.top + l.map_h);
    cairo_line_to(cr, px, l.top + l.map_h + 6);
    cairo_stroke(cr);
    const std::string t = Format(x);
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, px - ext.width / 2, l.top + l.map_h + 20);
    cairo_show_text(cr, t.c_str());
  }
  for (double y = std::ceil(y0 / tick) * tick; y <= y1 + 1e-9; y += tick) {
    const double py = l.top + l.map_h - (y - y0) * l.px_per_m;
    cairo_move_to(cr, l.left - 6, py);
    cairo_line_to(cr, l.left, py);
    cairo_stroke(cr);
    const std::string t = Format(y);
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, l.left - 10 - ext.width, py + ext.height / 2);
    cairo_show_text(cr, t.c_str());
  }
  cairo_move_to(cr, l.left + l.map_w / 2.0 - 20, l.top + l.map_h + 40);
  cairo_show_text(cr, "x [m]");
  cairo_save(cr);
  cairo_move_to(cr, 18, l.top + l.map_h / 2.0 + 15);
  cairo_rotate(cr, -M_PI / 2);
  cairo_show_text(cr, "y [m]");
  cairo_restore(cr);
}

void DrawTitle(cairo_t* cr, const GroundModel& ground, const RenderOptions& options, const Layout& l) {
  cairo_set_font_size(cr, 15);
  std::string title = options.title;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%sresolution %.3g m, %d x %d columns%s", title.empty() ? "" : "  ",
                ground.resolution_m(), ground.nx(), ground.ny(), options.below_m ? ", surfaces below the cut" : "");
  title += buf;
  cairo_move_to(cr, l.left, 30);
  cairo_show_text(cr, title.c_str());
}

// The classes' colours, the height shade and the scale bar, right of the map.
void DrawLegend(cairo_t* cr, const Picked& picked, const Layout& l, const RenderOptions& options) {
  const double lx = l.left + l.map_w + 20;
  double ly = l.top + 10;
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
  std::uint8_t marks = 0;
  if (options.column_marks) {
    for (std::uint8_t m : *options.column_marks) marks |= m;
  }
  if (marks & kMarkInferredFloor) entry(kInferredFloor, "inferred floor");
  if (marks & kMarkBlindBand) entry(kBlindBand, "blind band filled");
  if (marks & kMarkClosedHole) entry(kClosedHole, "hole closed above");
  if (marks) entry({0.4, 0.4, 0.4}, "(darker: not traversable)");
  ly += 8;
  cairo_set_source_rgb(cr, 0, 0, 0);
  char buf[160];
  std::snprintf(buf, sizeof buf, "shade: height %.2f .. %.2f m", std::isfinite(picked.h_min) ? picked.h_min : 0.0,
                std::isfinite(picked.h_max) ? picked.h_max : 0.0);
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
  // Scale bar: the longest 1/2/5 x 10^n metres that fits the legend column.
  double bar_m = NiceAtLeast(0.5 * (l.legend_w - 20) / l.px_per_m);
  if (bar_m * l.px_per_m > l.legend_w - 20) bar_m = NiceAtLeast(0.2 * (l.legend_w - 20) / l.px_per_m);
  const double bar_px = bar_m * l.px_per_m;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, lx, ly);
  cairo_line_to(cr, lx + bar_px, ly);
  cairo_stroke(cr);
  cairo_set_line_width(cr, 1);
  std::snprintf(buf, sizeof buf, "%s m", Format(bar_m).c_str());
  cairo_move_to(cr, lx, ly + 18);
  cairo_show_text(cr, buf);
}

}  // namespace

void RenderGroundPng(const GroundModel& ground, const std::string& png_path, const RenderOptions& options) {
  const Picked picked = PickSurfaces(ground, options);
  cairo_surface_t* raster = MapRaster(ground, picked, options);
  const Layout layout = LayOut(ground, options);
  cairo_surface_t* canvas = cairo_image_surface_create(CAIRO_FORMAT_RGB24, layout.width, layout.height);
  cairo_t* cr = cairo_create(canvas);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  DrawMap(cr, raster, ground, layout);
  DrawAxes(cr, ground, layout);
  DrawTitle(cr, ground, options, layout);
  DrawLegend(cr, picked, layout, options);
  cairo_destroy(cr);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> canvas_owner(canvas, cairo_surface_destroy);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> raster_owner(raster, cairo_surface_destroy);
  WriteSurfacePng(canvas, png_path);
}

}  // namespace capsule::maps
