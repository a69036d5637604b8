// Small math helpers shared by the models, templated on the scalar so that the same
// code runs on double, Ceres Jets and the optimizer's derivative types.
//
// Quaternions are stored as Eigen 4-vectors (w, x, y, z) and represent R_WB, the
// rotation from body B to world W: v_W = R_WB v_B.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace capsule::dynamics {

template <class T> using Vec2 = Eigen::Matrix<T, 2, 1>;
template <class T> using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T> using Vec4 = Eigen::Matrix<T, 4, 1>;
template <class T> using Mat3 = Eigen::Matrix<T, 3, 3>;

// R_WB from the unit quaternion q = (w, x, y, z).
template <class T>
Mat3<T> RotationFromQuaternion(const Vec4<T>& q) {
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  Mat3<T> R;
  R << T(1) - T(2) * (y * y + z * z), T(2) * (x * y - w * z), T(2) * (x * z + w * y),
      T(2) * (x * y + w * z), T(1) - T(2) * (x * x + z * z), T(2) * (y * z - w * x),
      T(2) * (x * z - w * y), T(2) * (y * z + w * x), T(1) - T(2) * (x * x + y * y);
  return R;
}

// Hamilton product a * b.
template <class T>
Vec4<T> QuaternionProduct(const Vec4<T>& a, const Vec4<T>& b) {
  Vec4<T> r;
  r << a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
      a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
      a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
      a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  return r;
}

template <class T>
Vec4<T> QuaternionConjugate(const Vec4<T>& q) {
  return Vec4<T>(q[0], -q[1], -q[2], -q[3]);
}

// q_dot = 1/2 q * (0, w_B): the attitude kinematics for a body-frame rate.
template <class T>
Vec4<T> QuaternionDerivative(const Vec4<T>& q, const Vec3<T>& w_B) {
  return T(0.5) * QuaternionProduct<T>(q, Vec4<T>(T(0), w_B[0], w_B[1], w_B[2]));
}

// Z-Y-X (yaw, pitch, roll) Euler angles to q, for set-up and reports only.
inline Vec4<double> QuaternionFromYawPitchRoll(double yaw, double pitch, double roll) {
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  return Vec4<double>(cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                      cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy);
}

// (yaw, pitch, roll) of q in the Z-Y-X convention. Pitch is the rotation about y_B:
// positive tilts the nose (x_B) down and the top (z_B) forward.
inline Vec3<double> YawPitchRollFromQuaternion(const Vec4<double>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  const double s = std::clamp(2 * (w * y - z * x), -1.0, 1.0);
  const double pitch = std::asin(s);
  const double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  return Vec3<double>(yaw, pitch, roll);
}

// Angle of the body's z axis from the world vertical (tilt), rad.
inline double TiltFromQuaternion(const Vec4<double>& q) {
  const double zz = 1 - 2 * (q[1] * q[1] + q[2] * q[2]);
  return std::acos(std::clamp(zz, -1.0, 1.0));
}

// Wraps an angle to (-pi, pi].
inline double WrapAngle(double a) {
  const double two_pi = 2 * M_PI;
  a = std::fmod(a + M_PI, two_pi);
  if (a <= 0) a += two_pi;
  return a - M_PI;
}

}  // namespace capsule::dynamics
