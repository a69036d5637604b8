#include "capsule/firmware_bridge/frames.h"

#include <algorithm>
#include <cmath>

namespace capsule::firmware_bridge {

Vec3 QuatToEulerZyx(const Quat& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const double pitch = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  return {roll, pitch, yaw};
}

Quat EulerZyxToQuat(const Vec3& rpy) {
  const double cr = std::cos(rpy[0] / 2), sr = std::sin(rpy[0] / 2);
  const double cp = std::cos(rpy[1] / 2), sp = std::sin(rpy[1] / 2);
  const double cy = std::cos(rpy[2] / 2), sy = std::sin(rpy[2] / 2);
  return {cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
          cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy};
}

double TiltAngle(const Quat& q) {
  // R(2,2) = 1 - 2 (x^2 + y^2): cosine of the angle between body z and world z.
  const double c = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

}  // namespace capsule::firmware_bridge
