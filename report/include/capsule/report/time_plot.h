// Time plots as PNG through gnuplot (Debian's gnuplot-nox, pngcairo terminal).
//
// A figure is a column of panels sharing the time axis; each panel holds named series.
// The data go to a temporary file, gnuplot draws them, and the temporary files are
// removed. gnuplot is looked up on PATH (CAPSULE_GNUPLOT overrides the program).
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace capsule::report {

struct Series {
  std::string label;
  std::vector<double> t_s;
  std::vector<double> y;
};

struct Panel {
  std::string y_label;     // with its unit, e.g. "speed (m/s)"
  std::vector<Series> series;
  bool log_scale = false;
};

struct TimeFigure {
  std::string title;
  std::vector<Panel> panels;
  int width_px = 1100;
  int panel_height_px = 220;
};

class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Draws `figure` into `png_path`, atomically (formats/output_file.h): gnuplot writes a
// temporary file beside it, which replaces png_path only when it is a whole PNG. Throws
// PlotError when gnuplot is missing or fails, or when a series' time and value lists
// differ in length; formats::OutputError when png_path cannot be written.
void WriteTimeFigurePng(const TimeFigure& figure, const std::string& png_path);

}  // namespace capsule::report
