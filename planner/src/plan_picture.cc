#include "capsule/planner/plan_picture.h"

#include <cairo.h>

#include "capsule/maps/png_output.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace capsule::planner {

using formats::Mode;

namespace {

struct Rgb {
  double r, g, b;
};

Rgb ModeColour(Mode m) {
  switch (m) {
    case Mode::kWheel: return {0.10, 0.30, 0.95};
    case Mode::kAir: return {1.00, 0.55, 0.00};
    case Mode::kTakeoff:
    case Mode::kLanding: return {0.85, 0.10, 0.60};
    case Mode::kTransition:  // no plan segment: on the wheels
    case Mode::kHold: return {0.10, 0.30, 0.95};
  }
  return {0, 0, 0};
}

void Triangle(cairo_t* cr, double x, double y, double s, bool up) {
  const double d = up ? -1 : 1;
  cairo_move_to(cr, x, y + d * s);
  cairo_line_to(cr, x - s, y - d * s);
  cairo_line_to(cr, x + s, y - d * s);
  cairo_close_path(cr);
}

// Where the picture's parts lie: the map of nx x ny columns, `scale` px a column, with
// the side view below it.
struct Layout {
  int nx = 0, ny = 0;
  double r = 0;         // voxel size [m]
  double scale = 0;     // px a column
  double px_per_m = 0;
  int margin = 50, map_w = 0, map_h = 0, side_h = 220;
  double x0_m = 0, y0_m = 0;  // the map's lower left corner [m]

  explicit Layout(const maps::GroundModel& ground)
      : nx(ground.nx()), ny(ground.ny()), r(ground.resolution_m()) {
    scale = std::max(1.0, std::floor(1000.0 / std::max(nx, ny)));
    px_per_m = scale / r;
    map_w = static_cast<int>(nx * scale);
    map_h = static_cast<int>(ny * scale);
    x0_m = ground.ColumnX(0) - r / 2;
    y0_m = ground.ColumnY(0) - r / 2;
  }
  int width() const { return map_w + 2 * margin; }
  int height() const { return map_h + side_h + 3 * margin; }
  double X(double x_m) const { return margin + (x_m - x0_m) * px_per_m; }
  double Y(double y_m) const { return margin + map_h - (y_m - y0_m) * px_per_m; }
};

// The highest surface of every column, green (traversable) or red, brighter higher;
// grey where there is none.
void DrawGround(cairo_t* cr, const maps::GroundModel& ground, const Layout& l) {
  double h_min = std::numeric_limits<double>::infinity(), h_max = -h_min;
  for (int j = 0; j < l.ny; ++j) {
    for (int i = 0; i < l.nx; ++i) {
      const int n = ground.SurfaceCount(i, j);
      if (n == 0) continue;
      const double h = ground.surface(maps::SurfaceId{ground.FirstSurface(i, j).value + n - 1}).height_m;
      h_min = std::min(h_min, h);
      h_max = std::max(h_max, h);
    }
  }
  const double span = h_max > h_min ? h_max - h_min : 1.0;
  for (int j = 0; j < l.ny; ++j) {
    for (int i = 0; i < l.nx; ++i) {
      const int n = ground.SurfaceCount(i, j);
      if (n == 0) {
        cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
      } else {
        const maps::Surface& s = ground.surface(maps::SurfaceId{ground.FirstSurface(i, j).value + n - 1});
        const double b = 0.45 + 0.55 * (s.height_m - h_min) / span;
        if (s.cell_class == maps::CellClass::kTraversable) {
          cairo_set_source_rgb(cr, 0.35 * b, 0.85 * b, 0.35 * b);
        } else {
          cairo_set_source_rgb(cr, 0.9 * b, 0.25 * b, 0.25 * b);
        }
      }
      cairo_rectangle(cr, l.margin + i * l.scale, l.margin + l.map_h - (j + 1) * l.scale, l.scale, l.scale);
      cairo_fill(cr);
    }
  }
}

// The path from above by mode, take-off and landing marks, start and goal.
void DrawPath(cairo_t* cr, const formats::Plan& plan, const Layout& l) {
  cairo_set_line_width(cr, 3);
  for (const auto& s : plan.segments) {
    const Rgb c = ModeColour(s.mode);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
      const auto& p = s.waypoints[k];
      if (k == 0) cairo_move_to(cr, l.X(p.x()), l.Y(p.y()));
      else cairo_line_to(cr, l.X(p.x()), l.Y(p.y()));
    }
    cairo_stroke(cr);
    if (s.mode == Mode::kTakeoff || s.mode == Mode::kLanding) {
      const auto& p = s.waypoints.front();
      Triangle(cr, l.X(p.x()), l.Y(p.y()), 9, s.mode == Mode::kTakeoff);
      cairo_fill(cr);
    }
  }
  if (!plan.segments.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_arc(cr, l.X(plan.start_W.x()), l.Y(plan.start_W.y()), 7, 0, 2 * M_PI);
    cairo_fill(cr);
    cairo_rectangle(cr, l.X(plan.goal_W.x()) - 7, l.Y(plan.goal_W.y()) - 7, 14, 14);
    cairo_fill(cr);
  }
}

// The title above the map and the map's extent and legend below it.
void DrawCaptions(cairo_t* cr, const std::string& title, const Layout& l) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 15);
  cairo_move_to(cr, l.margin, 30);
  cairo_show_text(cr, title.c_str());
  char buf[256];
  std::snprintf(buf, sizeof buf, "x %.1f..%.1f m (right), y %.1f..%.1f m (up); blue wheel, orange air, magenta take-off (up) / landing (down)",
                l.x0_m, l.x0_m + l.nx * l.r, l.y0_m, l.y0_m + l.ny * l.r);
  cairo_set_font_size(cr, 12);
  cairo_move_to(cr, l.margin, l.margin + l.map_h + 18);
  cairo_show_text(cr, buf);
}

// The side view below the map: the robot centre's height over path length, by mode.
void DrawSideView(cairo_t* cr, const formats::Plan& plan, const Layout& l) {
  const double top = l.margin * 2 + l.map_h;
  double total = 0, z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (const auto& s : plan.segments) {
    for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
      if (k > 0) total += (s.waypoints[k] - s.waypoints[k - 1]).norm();
      z_lo = std::min(z_lo, s.waypoints[k].z() - 0.2);
      z_hi = std::max(z_hi, s.waypoints[k].z() + 0.2);
    }
  }
  if (!(total > 0)) return;
  const double sx = l.map_w / total, sz = l.side_h / std::max(z_hi - z_lo, 0.5);
  cairo_set_source_rgb(cr, 0.95, 0.95, 0.95);
  cairo_rectangle(cr, l.margin, top, l.map_w, l.side_h);
  cairo_fill(cr);
  double along = 0;
  for (const auto& s : plan.segments) {
    const Rgb c = ModeColour(s.mode);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    for (std::size_t k = 0; k < s.waypoints.size(); ++k) {
      if (k > 0) along += (s.waypoints[k] - s.waypoints[k - 1]).norm();
      const double u = l.margin + along * sx, v = top + l.side_h - (s.waypoints[k].z() - z_lo) * sz;
      if (k == 0) cairo_move_to(cr, u, v);
      else cairo_line_to(cr, u, v);
    }
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  char buf[256];
  std::snprintf(buf, sizeof buf, "side view: robot centre height %.2f..%.2f m over path length 0..%.1f m", z_lo + 0.2,
                z_hi - 0.2, total);
  cairo_move_to(cr, l.margin, top + l.side_h + 18);
  cairo_show_text(cr, buf);
}

}  // namespace

void RenderPlanPng(const maps::GroundModel& ground, const formats::Plan& plan, const std::string& title,
                   const std::string& png_path) {
  const Layout layout(ground);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, layout.width(), layout.height()), cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr_owner(cairo_create(surface.get()), cairo_destroy);
  cairo_t* cr = cr_owner.get();
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  DrawGround(cr, ground, layout);
  DrawPath(cr, plan, layout);
  DrawCaptions(cr, title, layout);
  DrawSideView(cr, plan, layout);
  cairo_surface_flush(surface.get());
  maps::WriteSurfacePng(surface.get(), png_path);
}

}  // namespace capsule::planner
