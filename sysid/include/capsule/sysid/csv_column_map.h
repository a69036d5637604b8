// A column mapping: how another tool's CSV reads as the flight-log CSV (docs/formats.md)
// without editing it. A small YAML file names, for each signal, the other CSV's columns,
// their unit, their frame and an optional linear correction:
//
//   time:     {column: timestamp, unit: us}
//   gyro:     {columns: [gx, gy, gz], unit: deg/s, frame: FRD}
//   attitude: {columns: [q0, q1, q2, q3], frame: NED/FRD}
//   motors:   {columns: [u0, u1, u2, u3], unit: us}
//   battery_v: {column: vbat, unit: V, scale: 1.0, offset: 0.0}
//
// Each cell becomes value = sign * unit_factor * (scale * raw + offset): scale and offset
// correct the raw number in its own unit (a sensor's gain, a clock's origin), unit_factor
// takes the unit to SI, and sign turns the frame into the project's: FRD -> FLU and
// NED -> the z-up W negate y and z (the rotation by pi about x, as px4_log_series.h does for
// PX4), a NED/FRD quaternion becomes (w, x, -y, -z). Every frame change is such a sign, so
// the mapped reader is the flight-log CSV reader with one linear map per column.
// The motors' unit `us` (PWM pulse widths) makes motor_cmd PWM (LogSeries::motor_unit),
// which the robot file's airframe (command_unit, command_range, motor_outputs: the index
// into the mapped motor columns) turns into each rotor's command.
#pragma once

#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/robot/robot.h"

namespace capsule::sysid {

// A mapping file that cannot be used; what() names the file and the line.
class CsvColumnMapError : public InputError {
 public:
  using InputError::InputError;
};

// One column of the other CSV and the flight-log CSV column it is read as.
struct MappedColumn {
  std::string source;   // the other CSV's header name
  std::string target;   // the flight-log CSV's column (t_s, gyro_x_rad_s, motor3_cmd, ...)
  // value = to_si * (scale * raw + offset), to_si = sign * unit_factor
  double scale = 1.0;
  double offset = 0.0;  // in the column's unit
  double to_si = 1.0;
  int line = 0;         // the mapping file's line that names it
};

struct CsvColumnMap {
  std::string path;  // the mapping file
  std::vector<MappedColumn> columns;
  robot::MotorCommandUnit motor_unit = robot::MotorCommandUnit::kNormalised;
};

// The signals a mapping may name (time, mode, gyro, accel, attitude, ...), in the
// documented order.
const std::vector<std::string>& CsvColumnMapSignals();

CsvColumnMap LoadCsvColumnMap(const std::string& path);
// The same from text already in memory; `source` names it in messages.
CsvColumnMap ParseCsvColumnMap(const std::string& yaml_text, const std::string& source);

}  // namespace capsule::sysid
