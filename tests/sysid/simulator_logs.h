// Logs written by the project's closed-loop simulator (control::Simulator, its
// CsvLogWriter) for the sysid tests: an ICM20608-like IMU at 400 Hz, a flight along a
// wandering position reference and a roll forward and back on flat ground.
#pragma once

#include <cmath>
#include <string>

#include "capsule/control/simulator.h"
#include "capsule/control/terrain.h"
#include "capsule/robot/robot.h"

namespace capsule::sysid::testing {

// ICM20608 at 400 Hz: gyro 0.008 deg/s/sqrt(Hz), accelerometer 100 ug/sqrt(Hz) over a
// 200 Hz band; a turn-on bias; the estimator's 2.5 ms.
inline void SetIcm20608(robot::Robot* r) {
  r->sim.gyro_noise_rad_s = 0.008 * M_PI / 180 * std::sqrt(200.0);
  r->sim.accel_noise_mps2 = 100e-6 * 9.81 * std::sqrt(200.0);
  r->sim.gyro_bias_rad_s = 0.005;
  r->sim.accel_bias_mps2 = 0.08;
  r->sim.sensor_delay_s = 0.0025;
  r->sim.estimator_in_loop = 0;
}

// Runs `truth` for duration_s from `init` with the reference of ref_at(t, ref) and writes
// the CSV log to CAPSULE_BINARY_DIR/name; returns the path. A crash ends the run and the log.
template <class RefAt>
std::string SimulateToCsv(const robot::Robot& truth, const control::InitialState& init, double duration_s,
                          unsigned seed, const std::string& name, RefAt ref_at,
                          const control::ProfileTerrain& ground = control::FlatTerrain()) {
  const std::string path = std::string(CAPSULE_BINARY_DIR) + "/" + name;
  control::Simulator sim(truth, ground, init, seed);
  control::CsvLogWriter writer(path);
  control::Reference ref;
  const int steps = static_cast<int>(duration_s / sim.dt_s());
  for (int k = 0; k < steps && !sim.crashed(); ++k) {
    ref_at(sim.time_s(), &ref);
    sim.Step(ref);
    writer.Write(sim.last_row());
  }
  writer.Commit();  // the writer is atomic: the log is in place only once committed
  return path;
}

// In the air from 2 m, along a wandering position and yaw reference (phases from seed),
// with the whole physics of `truth` (propeller spin, the assemblies' inertia).
inline std::string FlyAndLog(const robot::Robot& truth, double duration_s, unsigned seed, const std::string& name) {
  control::InitialState init;
  init.mode = formats::Mode::kAir;
  init.p_WB = Eigen::Vector3d(0, 0, 2.0);
  const double ph = 0.7 * seed;
  return SimulateToCsv(truth, init, duration_s, seed, name, [ph](double t, control::Reference* ref) {
    ref->locomotion = control::Locomotion::kAir;
    ref->air.p_W = Eigen::Vector3d(1.2 * std::sin(2 * M_PI * 0.31 * t + ph), 0.9 * std::sin(2 * M_PI * 0.43 * t + 2 * ph),
                                   2.0 + 0.4 * std::sin(2 * M_PI * 0.57 * t + 3 * ph));
    ref->air.yaw_rad = 0.8 * std::sin(2 * M_PI * 0.23 * t + ph);
  });
}

// On flat ground in wheel mode, forward and back at varying speed with gentle turns.
inline std::string RollAndLog(const robot::Robot& truth, double duration_s, unsigned seed, const std::string& name) {
  control::InitialState init;
  init.mode = formats::Mode::kWheel;
  const double ph = 0.9 * seed;
  return SimulateToCsv(truth, init, duration_s, seed, name, [ph](double t, control::Reference* ref) {
    ref->locomotion = control::Locomotion::kWheel;
    ref->forward_speed_mps = 0.35 * std::sin(2 * M_PI * 0.12 * t + ph) + 0.15 * std::sin(2 * M_PI * 0.41 * t + 2 * ph);
    ref->yaw_rate_rad_s = 0.3 * std::sin(2 * M_PI * 0.07 * t + 3 * ph);
  });
}

// On a long ramp of slope `grade` (dz/dx) along x, in wheel mode, up and down it at
// varying speed without turning.
inline std::string RollOnRampAndLog(const robot::Robot& truth, double grade, double duration_s, unsigned seed,
                                    const std::string& name) {
  control::InitialState init;
  init.mode = formats::Mode::kWheel;
  const double ph = 0.9 * seed;
  const control::ProfileTerrain ramp({{-100.0, -100.0 * grade}, {100.0, 100.0 * grade}});
  return SimulateToCsv(
      truth, init, duration_s, seed, name,
      [ph](double t, control::Reference* ref) {
        ref->locomotion = control::Locomotion::kWheel;
        ref->forward_speed_mps = 0.35 * std::sin(2 * M_PI * 0.12 * t + ph) + 0.15 * std::sin(2 * M_PI * 0.41 * t + 2 * ph);
        ref->yaw_rate_rad_s = 0.0;
      },
      ramp);
}

}  // namespace capsule::sysid::testing
