#include "capsule/sysid/multirotor.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "capsule/robot/robot_file.h"

namespace capsule::sysid {
namespace {

Eigen::Vector3d Vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// The robot file's motor outputs and command range, checked by its validation.
void SetOutputs(const robot::Robot& robot, Airframe* a) {
  a->outputs = robot.airframe.motor_outputs;
  a->command_unit = robot.airframe.command_unit;
  a->command_lo = robot.airframe.command_range[0];
  a->command_hi = robot.airframe.command_range[1];
}

}  // namespace

bool Airframe::tilting() const {
  return std::any_of(rotors.begin(), rotors.end(), [](const RotorLayout& r) { return r.servo.has_value(); });
}

int Airframe::servo_count() const {
  int n = 0;
  for (const auto& r : rotors) {
    if (r.servo) n = std::max(n, *r.servo + 1);
  }
  return n;
}

Airframe AirframeOf(const robot::Robot& robot) {
  Airframe a;
  SetOutputs(robot, &a);
  if (robot.airframe.model == robot::AirframeModel::kBicopter) {
    a.name = "bi-copter";
    for (int i = 0; i < 2; ++i) {
      RotorLayout r;
      r.position_m = Eigen::Vector3d(0, (i == 0 ? 0.5 : -0.5) * robot.geometry.rotor_spacing_m, 0);
      r.tilt_axis = Eigen::Vector3d::UnitY();
      r.spin = i == 0 ? 1.0 : -1.0;
      r.servo = i;
      a.rotors.push_back(r);
    }
    return a;
  }
  a.name = "multirotor (" + std::to_string(robot.airframe.rotors.size()) + " rotors)";
  for (const auto& in : robot.airframe.rotors) {
    RotorLayout r;
    r.position_m = Vec(in.position_m);
    r.axis = Vec(in.axis).normalized();  // the robot file accepts 1 % off unit length
    const Eigen::Vector3d e = Vec(in.tilt_axis);
    r.tilt_axis = e.norm() > 0 ? Eigen::Vector3d(e.normalized()) : Eigen::Vector3d::Zero();
    r.spin = in.spin;
    r.servo = in.servo;
    a.rotors.push_back(r);
  }
  return a;
}

TimeSeries RotorCommands(const LogSeries& log, const Airframe& airframe) {
  if (log.motor_cmd.empty()) throw std::invalid_argument(log.source + ": the log has no motor commands (motor_cmd)");
  if (log.motor_unit != airframe.command_unit) {
    throw std::invalid_argument(log.source + ": the log's motor outputs are " + robot::ToString(log.motor_unit) +
                                ", the robot file's airframe.command_unit is " +
                                robot::ToString(airframe.command_unit) +
                                " (set airframe.command_unit and airframe.command_range to what the log holds)");
  }
  TimeSeries u;
  u.t_s = log.motor_cmd.t_s;
  u.values.resize(log.motor_cmd.values.rows(), static_cast<Eigen::Index>(airframe.outputs.size()));
  for (std::size_t i = 0; i < airframe.outputs.size(); ++i) {
    const int out = airframe.outputs[i];
    if (out >= log.motor_cmd.dims()) {
      throw std::invalid_argument(log.source + ": airframe.motor_outputs[" + std::to_string(i) + "] is output " +
                                  std::to_string(out) + ", but the log has " + std::to_string(log.motor_cmd.dims()) +
                                  " motor outputs (0 to " + std::to_string(log.motor_cmd.dims() - 1) + ")");
    }
    const double span = airframe.command_hi - airframe.command_lo;
    u.values.col(static_cast<Eigen::Index>(i)) =
        ((log.motor_cmd.values.col(out).array() - airframe.command_lo) / span).cwiseMax(0.0).cwiseMin(1.0);
  }
  return u;
}

std::vector<int> ActiveOutputsNotRotors(const LogSeries& log, const Airframe& airframe) {
  std::vector<int> out;
  if (log.motor_unit != airframe.command_unit) return out;
  for (int j = 0; j < log.motor_cmd.dims(); ++j) {
    if (std::find(airframe.outputs.begin(), airframe.outputs.end(), j) != airframe.outputs.end()) continue;
    const auto col = log.motor_cmd.values.col(j);
    if (col.maxCoeff() - col.minCoeff() > 0.05 * (airframe.command_hi - airframe.command_lo)) out.push_back(j);
  }
  return out;
}

Eigen::Vector3d ThrustDirection(const RotorLayout& r, double tilt_rad) {
  if (!r.servo) return r.axis;
  const double c = std::cos(tilt_rad), s = std::sin(tilt_rad);
  const Eigen::Vector3d& e = r.tilt_axis;
  return r.axis * c + e.cross(r.axis) * s + e * e.dot(r.axis) * (1 - c);
}

void MultirotorWrench_B(const Airframe& airframe, const Eigen::VectorXd& thrust_n, const Eigen::VectorXd& tilt_rad,
                        double com_offset_x_m, double rotor_height_m, double drag_torque_coeff_m,
                        Eigen::Vector3d* force_B, Eigen::Vector3d* torque_B) {
  force_B->setZero();
  torque_B->setZero();
  const Eigen::Vector3d offset(-com_offset_x_m, 0, rotor_height_m);
  for (std::size_t i = 0; i < airframe.rotors.size(); ++i) {
    const RotorLayout& r = airframe.rotors[i];
    const Eigen::Index ii = static_cast<Eigen::Index>(i);
    const Eigen::Vector3d f = thrust_n[ii] * ThrustDirection(r, r.servo ? tilt_rad[ii] : 0.0);
    *force_B += f;
    *torque_B += (r.position_m + offset).cross(f) - r.spin * drag_torque_coeff_m * f;
  }
}

double RotorSpeedFraction(double thrust_n, double max_thrust_n) {
  return std::sqrt(std::max(thrust_n, 0.0) / max_thrust_n);
}

void RotorDragWrench_B(const Airframe& airframe, const Eigen::VectorXd& thrust_n, const Eigen::VectorXd& tilt_rad,
                       const RotorDragParams& p, const Eigen::Vector3d& v_B, Eigen::Vector3d* force_B,
                       Eigen::Vector3d* torque_B) {
  force_B->setZero();
  torque_B->setZero();
  const Eigen::Vector3d offset(-p.com_offset_x_m, 0, p.rotor_height_m);
  for (std::size_t i = 0; i < airframe.rotors.size(); ++i) {
    const RotorLayout& r = airframe.rotors[i];
    const Eigen::Index ii = static_cast<Eigen::Index>(i);
    const Eigen::Vector3d t = ThrustDirection(r, r.servo ? tilt_rad[ii] : 0.0);
    const double n = RotorSpeedFraction(thrust_n[ii], p.max_thrust_n);
    const Eigen::Vector3d v_disc = v_B - t * t.dot(v_B);
    const Eigen::Vector3d f = -p.drag_n_s_m * n * v_disc;
    *force_B += f;
    *torque_B += (r.position_m + offset).cross(f) - p.moment_n_s * n * t.cross(v_B);
  }
}

}  // namespace capsule::sysid
