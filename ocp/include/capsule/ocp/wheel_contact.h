// The ground's contact limits of a wheel segment, as figures of its solved knots: each
// wheel's normal force against its margin and the friction it needs against mu times
// that force (the rows WheelProblem keeps at every knot: wheel.h, src/wheel_contact_rows.h,
// docs/ocp.md "Wheel contact").
#pragma once

#include <limits>
#include <optional>
#include <string>

#include "capsule/ocp/params.h"
#include "capsule/ocp/settings.h"
#include "capsule/ocp/wheel.h"

namespace capsule::ocp {

// N_min: wheel_normal_force_margin x the static load of a wheel on level ground, M g / 2 (N).
double MinWheelNormalForce(const OcpParams& params, const OcpSettings& settings);

// The smallest slack of each kind over the knots and both wheels (N):
//   normal   min N_i - N_min
//   friction min mu N_i - |(F_t,i, L_i)|
// negative where a limit is not kept.
struct WheelContactSlack {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double normal_n = kNone;
  int normal_knot = 0, normal_wheel = 1;      // wheel 1 is the left one
  double friction_n = kNone;
  int friction_knot = 0, friction_wheel = 1;
};
WheelContactSlack ContactSlack(const OcpParams& params, const OcpSettings& settings, const WheelKnots& knots);

// The contact limit the knots break most (in N), if any breaks by more than tolerance_n:
// the normal force's margin where it is broken (a wheel short of load is short of
// friction too), else the friction's.
struct ContactShortfall {
  bool normal = true;     // the normal force's margin, else the friction's
  int knot = 0, wheel = 1;
  double t_s = 0;         // the knot's time from the segment's start
  double normal_n = 0;    // N_i there
  double friction_n = 0;  // |(F_t,i, L_i)| there
  double min_normal_n = 0;
  double friction_coefficient = 0;
  std::string limit() const;        // "wheel 1 normal force", "wheel 2 friction"
  // What the motion needs against the limit, for people, at t0_s + t_s on the caller's clock.
  std::string Describe(double t0_s) const;
};
std::optional<ContactShortfall> WorstContactShortfall(const OcpParams& params, const OcpSettings& settings,
                                                      const WheelKnots& knots, double tolerance_n);

}  // namespace capsule::ocp
