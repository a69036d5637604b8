// Time plots of a closed-loop run (onboard mode, speed, altitude, thrust, tilt, pitch, power, energy by
// mode), collected from the simulator's log rows. Shared by `simulate --png` and the
// mission report. Energy by mode is the integral of the battery power over the time spent
// in each onboard mode (rectangle rule at the log rate); every `every`-th row is kept.
// The tilt panel is left out of a run that never left the ground.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "capsule/control/simulator.h"
#include "capsule/report/time_plot.h"

namespace capsule::mission {

class SimFigureRecorder {
 public:
  // Keeps one row in `every` (400 Hz runs of minutes stay a few thousand points).
  explicit SimFigureRecorder(int every = 8) : every_(every) {}
  void Add(const control::LogRow& row);
  report::TimeFigure Figure(const std::string& title) const;

 private:
  int every_;
  long count_ = 0;
  std::vector<double> t_, mode_, speed_, z_, thrust1_, thrust2_, tilt1_, tilt2_, pitch_, power_;
  std::array<double, control::kModeCount> energy_{};
  std::array<std::vector<double>, control::kModeCount> energy_series_;
  double last_t_ = 0;
};

}  // namespace capsule::mission
