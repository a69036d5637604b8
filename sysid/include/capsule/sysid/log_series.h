// The reader-side view of a flight log that the estimator consumes, whatever the file
// format: one time series per signal, in the project's frames (docs/dynamics.md, "Frames
// and conventions": W z up, B = FLU at the centre of mass, R_WB as a unit quaternion w first),
// and their alignment onto one time base.
//
// Alignment resamples every signal on the grid t_k = t_begin + k / rate_hz over the span
// that all present signals cover, t_begin = max_i t_i,first and t_end = min_i t_i,last:
//   linear:   y(t) = y_j + (t - t_j) / (t_j+1 - t_j) * (y_j+1 - y_j),  t_j <= t < t_j+1,
//   attitude: normalised linear interpolation of the quaternions, after flipping q_j+1 to
//             the hemisphere of q_j (q and -q are the same rotation),
//   mode:     the previous sample (zero-order hold).
// Each signal's dropouts are decided at its own rate: a gap t_j+1 - t_j is a dropout when
// it is longer than both max_gap_s and gap_intervals times the signal's median sample
// interval (a 1 Hz land detector is not a dropout of a 400 Hz IMU, and a 10 Hz actuator
// topic is not one either). A grid point strictly inside a dropout of a measured signal is
// invalid; the samples at a gap's ends are valid. Auxiliary signals (the mode, a state
// held between its samples; votes such as the position) neither limit the span nor
// invalidate the measurements: their gaps mark their own validity.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "capsule/formats/mode.h"
#include "capsule/robot/robot.h"

namespace capsule::sysid {

// A log's mode is the mode manager's state (formats::Mode, wheel .. landing), as the
// flight-log CSV writes its name (docs/formats.md, `mode`) and TimeSeries `mode` its
// number. PX4 logs give only on the ground (kWheel) or in the air (kAir).
// Parses a CSV mode text; returns false for anything else (hold is no onboard mode).
bool ParseLogMode(std::string_view text, formats::Mode* mode);

// Samples of one signal: t_s[i] (s since the start of the log, non-decreasing) and the
// row values.row(i), one column per component.
struct TimeSeries {
  std::vector<double> t_s;
  Eigen::MatrixXd values;

  std::size_t size() const { return t_s.size(); }
  bool empty() const { return t_s.empty(); }
  int dims() const { return static_cast<int>(values.cols()); }
  double begin_s() const { return t_s.front(); }
  double end_s() const { return t_s.back(); }
  // Mean sample rate over the series (0 for fewer than two samples).
  double MeanRateHz() const;
};

enum class Interpolation { kLinear, kQuaternion, kPrevious };


struct LogSeries {
  std::string source;            // file the series were read from
  TimeSeries gyro_rad_s;         // w_WB_B, rad/s (3)
  TimeSeries accel_mps2;         // specific force in B, m/s^2; +9.81 on z at rest level (3)
  TimeSeries attitude_wxyz;      // R_WB (4)
  TimeSeries position_m;         // p_WB in W, m (3)
  TimeSeries velocity_mps;       // v_WB_W, m/s (3)
  TimeSeries motor_cmd;          // actuator outputs as logged, column j = output j (unit below)
  TimeSeries thrust_n;           // rotor thrusts where known (simulator truth), N
  TimeSeries servo_cmd_rad;      // tilt commands, rad
  TimeSeries servo_rad;          // servo angle relative to the body, rad
  TimeSeries servo_rate_rad_s;   // servo angular velocity relative to the body, rad/s
  TimeSeries wheel_cmd_rad_s;    // wheel speed commands relative to the body, rad/s
  TimeSeries battery_v;          // battery terminal voltage, V (1)
  TimeSeries battery_a;          // battery current, A (1)
  TimeSeries mode;               // formats::Mode as a number (1)
  // What motor_cmd's values are: normalised commands (PX4 actuator_motors, the flight-log
  // CSV) or PWM pulse widths (PX4 actuator_outputs); the robot file's airframe maps them
  // to each rotor's u in [0, 1] (multirotor.h, RotorCommands).
  robot::MotorCommandUnit motor_unit = robot::MotorCommandUnit::kNormalised;
  std::vector<std::string> notes;  // where each signal came from, what was left out
};

// The signals of a LogSeries, for code that walks all of them (printing, alignment).
struct LogSignal {
  std::string_view name;
  TimeSeries LogSeries::*member;
  Interpolation interpolation;
};
const std::vector<LogSignal>& LogSignals();

// The value of `series` at time t_s (begin_s() <= t_s <= end_s(), else std::out_of_range).
Eigen::VectorXd Interpolate(const TimeSeries& series, double t_s, Interpolation interpolation);

struct AlignOptions {
  double rate_hz = 400.0;
  double max_gap_s = 0.1;       // the shortest gap that is a dropout, for every signal
  double gap_intervals = 3.0;   // and a dropout is longer than this many of its own intervals
  // Signals read as votes or states, not as measurements: their span does not limit the
  // grid (outside it they hold their end values and are invalid) and their dropouts mark
  // only their own validity. The mode is a state held between its samples.
  std::vector<TimeSeries LogSeries::*> auxiliary = {&LogSeries::mode};
};

// One present signal's sampling, as the alignment judged it.
struct SignalTiming {
  std::string_view name;
  double median_interval_s = 0.0;
  double max_gap_s = 0.0;        // its dropout threshold
  std::size_t dropouts = 0;      // gaps longer than that, within the grid's span
  double dropout_s = 0.0;        // their total length
};

struct AlignedLog {
  std::vector<double> t_s;  // the common time base
  LogSeries series;         // every present signal sampled at t_s (absent ones stay empty)
  std::vector<bool> valid;  // per grid point: no measured (non-auxiliary) signal in a dropout
  // Per present auxiliary signal: per grid point, inside its span and not in a dropout.
  std::vector<std::pair<TimeSeries LogSeries::*, std::vector<bool>>> auxiliary_valid;
  std::vector<SignalTiming> timing;  // the present signals, in LogSignals() order

  // The validity of auxiliary signal `signal` (nullptr when absent or not auxiliary).
  const std::vector<bool>* AuxiliaryValid(TimeSeries LogSeries::*signal) const;
};

// Throws std::invalid_argument when no measured signal is present, the measured signals
// do not overlap in time, or the options are out of range; the message names the signals
// and their spans. Also, before any allocation, when the grid would hold more than
// kMaxAlignedRowsPerSample rows for each sample of the densest signal (timestamps in
// milliseconds or nanoseconds read as seconds stretch a log's span 1000 or 1e9 times),
// or more than kMaxAlignedRows rows in all.
constexpr double kMaxAlignedRowsPerSample = 100;
constexpr double kMaxAlignedRows = 5e7;  // 35 hours at 400 Hz
AlignedLog AlignLog(const LogSeries& log, const AlignOptions& options = {});

// `log` with only the samples at begin_s <= t <= end_s of every signal (a mode, a state
// held between samples, also keeps its last sample before begin_s, so the window starts in
// the mode it is in).
LogSeries CropLog(const LogSeries& log, double begin_s, double end_s);

// `log` with only `signals` (and its source): what a fit aligns, so that the common span
// and the gaps are those of the signals it reads.
LogSeries SelectSignals(const LogSeries& log, std::initializer_list<TimeSeries LogSeries::*> signals);

// The alignment the fits use: rate_hz, and a gap is a dropout above 5 grid steps and 3
// of its signal's own sample intervals.
AlignOptions FitAlignment(double rate_hz);

// Whether grid point k of `a` is valid, its mode signal (present) too, and reads `mode`.
bool InMode(const AlignedLog& a, std::size_t k, formats::Mode mode);

}  // namespace capsule::sysid
