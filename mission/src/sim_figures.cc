#include "capsule/mission/sim_figures.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "capsule/dynamics/math.h"

namespace capsule::mission {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180 / M_PI;
}  // namespace

void SimFigureRecorder::Add(const control::LogRow& row) {
  const int mode = static_cast<int>(row.mode);
  energy_[mode] += row.power_w * (row.t_s - last_t_);
  last_t_ = row.t_s;
  if (count_++ % every_ != 0) return;
  const bool in_air =
      row.mode == control::Mode::kAir || row.mode == control::Mode::kLanding || row.mode == control::Mode::kTakeoff;
  t_.push_back(row.t_s);
  speed_.push_back(row.v_W.norm());
  z_.push_back(row.p_W[2]);
  thrust1_.push_back(row.thrust_n[0]);
  thrust2_.push_back(row.thrust_n[1]);
  tilt1_.push_back(in_air ? dynamics::WrapAngle(row.servo_rad[0]) * kRadToDeg : kNaN);
  tilt2_.push_back(in_air ? dynamics::WrapAngle(row.servo_rad[1]) * kRadToDeg : kNaN);
  pitch_.push_back(dynamics::YawPitchRollFromQuaternion(row.q_WB)[1] * kRadToDeg);
  power_.push_back(std::max(row.power_w, 1e-3));
  mode_.push_back(mode);
  for (int m = 0; m < control::kModeCount; ++m) energy_series_[m].push_back(energy_[m]);
}

report::TimeFigure SimFigureRecorder::Figure(const std::string& title) const {
  report::TimeFigure f;
  f.title = title;
  // One series a mode, at the mode's index while in it, so that the legend names them.
  report::Panel modes{"onboard mode", {}, false};
  for (int m = 0; m < control::kModeCount; ++m) {
    std::vector<double> y(mode_.size(), kNaN);
    bool any = false;
    for (size_t i = 0; i < mode_.size(); ++i) {
      if (static_cast<int>(mode_[i]) == m) {
        y[i] = m;
        any = true;
      }
    }
    if (any) modes.series.push_back({std::to_string(m) + " " + control::ModeName(static_cast<control::Mode>(m)), t_, y});
  }
  // Two isolated points (no line between them, no key entry) keep the modes off the
  // panel's borders: gnuplot autoscales to them.
  if (!t_.empty()) modes.series.push_back({"", {t_.front(), t_.front(), t_.back()}, {-0.5, kNaN, control::kModeCount - 0.5}});
  f.panels.push_back(modes);
  f.panels.push_back({"speed (m/s)", {{"|v|", t_, speed_}}});
  f.panels.push_back({"altitude of the COM (m)", {{"z", t_, z_}}});
  f.panels.push_back({"rotor thrust (N)", {{"rotor 1", t_, thrust1_}, {"rotor 2", t_, thrust2_}}});
  // A run that never flew has no tilt to draw (and gnuplot refuses an all-NaN panel).
  if (std::any_of(tilt1_.begin(), tilt1_.end(), [](double v) { return std::isfinite(v); })) {
    f.panels.push_back({"tilt in the air (deg)", {{"rotor 1", t_, tilt1_}, {"rotor 2", t_, tilt2_}}});
  }
  f.panels.push_back({"body pitch (deg)", {{"pitch", t_, pitch_}}});
  f.panels.push_back({"electrical power (W)", {{"power", t_, power_}}, true});
  report::Panel energy{"cumulative energy (J)", {}, false};
  for (int m = 0; m < control::kModeCount; ++m) {
    if (energy_[m] <= 0) continue;
    energy.series.push_back({control::ModeName(static_cast<control::Mode>(m)), t_, energy_series_[m]});
  }
  f.panels.push_back(energy);
  return f;
}

}  // namespace capsule::mission
