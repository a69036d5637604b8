// Built-in closed-loop scenarios that reproduce the paper's experiments (Sec. IV):
//
//   hover    hold position 1 m up for 10 s
//   circle   roll at 0.5 m/s on a 1 m radius circle for 60 s (the ground power test)
//   fly      fly straight at 0.5 m/s, 1.5 m up, for 30 s (the aerial power test)
//   climb    roll at 0.5 m/s up a 10 degree incline onto a platform
//   cliff    roll up the incline, transition on the platform, take off, fly over the
//            cliff, land on the lower ground and roll on (the paper's first task)
#pragma once

#include <array>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "capsule/control/simulator.h"
#include "capsule/robot/robot.h"

namespace capsule::control {

struct ScenarioInfo {
  std::string name;
  std::string description;
};

const std::vector<ScenarioInfo>& Scenarios();

struct ScenarioResult {
  std::string name;
  double duration_s = 0;
  std::array<ModeTotals, formats::kOnboardModeCount> totals{};
  bool crashed = false;
  std::string crash_reason;  // Simulator::crash_reason(); empty without a crash
  bool completed = false;  // the scenario's script reached its end
  // Named figures, keys ending in their unit (position_rmse_m, ...), in a fixed order.
  std::vector<std::pair<std::string, double>> metrics;
  // Why the metrics are undefined (empty while they are defined): after a divergence
  // the state, and every error measured from it, describes no robot (or is NaN).
  std::string metrics_undefined_reason;
  std::vector<std::pair<double, std::string>> events;  // (t_s, what), mode switches etc.
};

using LogSink = std::function<void(const LogRow&)>;

// Runs a built-in scenario; throws std::invalid_argument for an unknown name.
// `log` (optional) receives every control step.
ScenarioResult RunScenario(const std::string& name, const robot::Robot& robot, unsigned seed = 1,
                           const LogSink& log = nullptr);

// The cliff scenario's terrain (also used by tests and the trajectory follower).
ProfileTerrain CliffTerrain();

}  // namespace capsule::control
