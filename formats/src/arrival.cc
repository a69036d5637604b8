#include "capsule/formats/arrival.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

namespace capsule::formats {

double ArrivalToleranceM(double resolution_m) {
  return resolution_m > 0 ? std::max(kArrivalVoxels * resolution_m, kArrivalMinM) : kArrivalMinM;
}

Arrival ArrivalOf(const Eigen::Vector3d& p_end, const Eigen::Vector3d& p_goal, double tolerance_m) {
  Arrival a;
  a.p_end = p_end;
  a.p_goal = p_goal;
  a.tolerance_m = tolerance_m;
  a.distance_m = (p_end - p_goal).norm();
  a.reached = a.distance_m <= tolerance_m;
  return a;
}

std::string Arrival::Text() const {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);
  auto point = [&s](const Eigen::Vector3d& p) { s << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")"; };
  s << (reached ? "ended " : "stopped ") << distance_m << " m " << (reached ? "from" : "short of") << " the end: at ";
  point(p_end);
  s << ", the end ";
  point(p_goal);
  s << ", tolerance " << tolerance_m << " m";
  return s.str();
}

}  // namespace capsule::formats
