// What every fit of sysid reports about one estimated parameter, and how a fit ended.
#pragma once

#include <string>

namespace capsule::sysid {

struct FitParameter {
  std::string key;     // the robot file's dotted key (what --set takes)
  double prior = 0.0;
  double estimate = 0.0;
  double sigma = 0.0;  // 1-sigma; 0 when not identifiable
  bool identifiable = false;
  std::string reason;  // why the log does not identify it (empty when it does)
};

// kFailed: the solve converged to something the fit refuses to report as a result (a
// sensor delay at the edge of its search, an accelerometer bias far outside any sensor's,
// a physically impossible estimate, a fitted robot file that fails its checks): the
// reason is in the fit's `failure`, and no robot file is written from it.
enum class FitStatus { kConverged, kNotConverged, kNotEnoughData, kFailed };

}  // namespace capsule::sysid
