#include "capsule/control/scenarios.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace capsule::control {

using formats::Mode;

namespace {

constexpr double kDegToRad = M_PI / 180;

// Straight-line reference from a to b at `speed`, accelerating and braking at `accel`.
AerialReference LineReference(const Vec3<double>& a, const Vec3<double>& b, double speed, double accel, double t,
                              double yaw) {
  AerialReference ref;
  ref.yaw_rad = yaw;
  const Vec3<double> d = b - a;
  const double L = d.norm();
  if (L < 1e-9) {
    ref.p_W = b;
    return ref;
  }
  const Vec3<double> e = d / L;
  // Trapezoidal speed profile (triangular when the line is short).
  double v_peak = speed, t_acc = speed / accel;
  if (accel * t_acc * t_acc > L) {
    t_acc = std::sqrt(L / accel);
    v_peak = accel * t_acc;
  }
  const double d_acc = 0.5 * accel * t_acc * t_acc;
  const double t_cruise = (L - 2 * d_acc) / v_peak;
  const double T = 2 * t_acc + t_cruise;
  double s, v, acc;
  if (t <= 0) {
    s = 0, v = 0, acc = 0;
  } else if (t < t_acc) {
    s = 0.5 * accel * t * t, v = accel * t, acc = accel;
  } else if (t < t_acc + t_cruise) {
    s = d_acc + v_peak * (t - t_acc), v = v_peak, acc = 0;
  } else if (t < T) {
    const double tb = T - t;
    s = L - 0.5 * accel * tb * tb, v = accel * tb, acc = -accel;
  } else {
    s = L, v = 0, acc = 0;
  }
  ref.p_W = a + s * e;
  ref.v_W = v * e;
  ref.a_W = acc * e;
  return ref;
}

double LineDuration(const Vec3<double>& a, const Vec3<double>& b, double speed, double accel) {
  const double L = (b - a).norm();
  const double t_acc = speed / accel;
  if (accel * t_acc * t_acc > L) return 2 * std::sqrt(L / accel);
  return 2 * t_acc + (L - accel * t_acc * t_acc) / speed;
}

// Accumulates squared errors for RMS figures.
struct Rms {
  double sum = 0;
  long n = 0;
  double max = 0;
  void Add(double e) {
    sum += e * e;
    ++n;
    max = std::max(max, std::abs(e));
  }
  double Value() const { return n ? std::sqrt(sum / n) : 0.0; }
};

bool AllFinite(const std::vector<std::pair<std::string, double>>& metrics) {
  return std::all_of(metrics.begin(), metrics.end(), [](const auto& m) { return std::isfinite(m.second); });
}

struct Run {
  Simulator sim;
  ScenarioResult result;
  const LogSink& log;
  Mode last_mode;

  Run(const SimulatorParams& params, const Terrain& terrain, const InitialState& init, unsigned seed,
      const std::string& name, const LogSink& sink)
      : sim(params, terrain, init, seed), log(sink), last_mode(init.mode) {
    result.name = name;
  }

  // A crash ends the run: no step, row or event after it.
  void Step(const Reference& ref) {
    if (sim.crashed()) return;
    const SimEvent ev = sim.Step(ref);
    if (log) log(sim.last_row());
    if (sim.mode() != last_mode) {
      result.events.emplace_back(sim.time_s(), std::string("mode ") + formats::ToString(sim.mode()));
      last_mode = sim.mode();
    }
    const std::string what = EventText(ev, sim);
    if (!what.empty()) result.events.emplace_back(sim.time_s(), what);
  }

  ScenarioResult Finish(bool completed) {
    result.duration_s = sim.time_s();
    result.totals = sim.totals();
    result.crashed = sim.crashed();
    result.crash_reason = sim.crash_reason();
    result.completed = completed;
    result.metrics_undefined_reason = UndefinedTrackingReason(sim, AllFinite(result.metrics));
    return std::move(result);
  }
};

Reference WheelRef(double speed, double yaw_rate) {
  Reference r;
  r.locomotion = Locomotion::kWheel;
  r.forward_speed_mps = speed;
  r.yaw_rate_rad_s = yaw_rate;
  return r;
}

// At rest in the air with the centre of mass at p_WB.
InitialState InAirAt(const Vec3<double>& p_WB) {
  InitialState init;
  init.mode = Mode::kAir;
  init.p_WB = p_WB;
  return init;
}

// Flies the aerial reference ref_at(t) for duration_s; the COM's position error from it
// makes the metrics.
template <class ReferenceAt>
ScenarioResult FlyAerialReference(Run* run, double duration_s, ReferenceAt ref_at) {
  Rms error;
  const int steps = static_cast<int>(duration_s / run->sim.dt_s());
  for (int k = 0; k < steps; ++k) {
    Reference ref;
    ref.locomotion = Locomotion::kAir;
    ref.air = ref_at(run->sim.time_s());
    run->Step(ref);
    error.Add((run->sim.ComPosition_W() - ref.air.p_W).norm());
  }
  run->result.metrics = {{"position_rmse_m", error.Value()}, {"max_position_error_m", error.max}};
  return run->Finish(true);
}

ScenarioResult Hover(const SimulatorParams& params, unsigned seed, const LogSink& log) {
  const ProfileTerrain ground = FlatTerrain();
  const InitialState init = InAirAt(Vec3<double>(0, 0, 1.0));
  Run run(params, ground, init, seed, "hover", log);
  AerialReference hold;
  hold.p_W = init.p_WB;
  return FlyAerialReference(&run, 10.0, [&hold](double) { return hold; });
}

ScenarioResult Circle(const SimulatorParams& params, unsigned seed, const LogSink& log) {
  const ProfileTerrain ground = FlatTerrain();
  InitialState init;
  Run run(params, ground, init, seed, "circle", log);
  const double v = 0.5, radius = 1.0;
  Rms speed, yaw_rate;
  const int steps = static_cast<int>(60.0 / run.sim.dt_s());
  for (int k = 0; k < steps; ++k) {
    const double t = run.sim.time_s();
    const double ramp = std::min(1.0, t / 1.0);
    run.Step(WheelRef(v * ramp, v / radius * ramp));
    if (t > 5) {
      speed.Add(run.sim.ForwardSpeed() - v);
      yaw_rate.Add(run.sim.BodyRate_B()[2] / std::cos(run.sim.Pitch()) - v / radius);
    }
  }
  run.result.metrics = {{"speed_rmse_mps", speed.Value()}, {"yaw_rate_rmse_rad_s", yaw_rate.Value()}};
  return run.Finish(true);
}

ScenarioResult Fly(const SimulatorParams& params, unsigned seed, const LogSink& log) {
  const ProfileTerrain ground = FlatTerrain();
  const InitialState init = InAirAt(Vec3<double>(0, 0, 1.5));
  Run run(params, ground, init, seed, "fly", log);
  const Vec3<double> end(15, 0, 1.5);
  const double speed = 0.5, accel = 0.5;
  return FlyAerialReference(&run, LineDuration(init.p_WB, end, speed, accel) + 2, [&](double t) {
    return LineReference(init.p_WB, end, speed, accel, t, 0);
  });
}

ScenarioResult Climb(const SimulatorParams& params, unsigned seed, const LogSink& log) {
  const double rise = 1.0, start = 2.0;
  const double end = start + rise / std::tan(10 * kDegToRad);
  const ProfileTerrain ground({{start, 0.0}, {end, rise}});
  InitialState init;
  Run run(params, ground, init, seed, "climb", log);
  Rms speed, flat_speed;
  double max_pitch = 0;
  const int steps = static_cast<int>(25.0 / run.sim.dt_s());
  for (int k = 0; k < steps; ++k) {
    const double t = run.sim.time_s();
    run.Step(WheelRef(0.5 * std::min(1.0, t), 0));
    const double x = run.sim.CentrePosition_W()[0];
    if (x > start + 1.0 && x < end - 0.2) speed.Add(run.sim.ForwardSpeed() - 0.5);
    if (x > 0.5 && x < start - 0.1) flat_speed.Add(run.sim.ForwardSpeed() - 0.5);
    max_pitch = std::max(max_pitch, std::abs(run.sim.Pitch()));
  }
  run.result.metrics = {{"incline_speed_rmse_mps", speed.Value()},
                        {"flat_speed_rmse_mps", flat_speed.Value()},
                        {"max_pitch_deg", max_pitch / kDegToRad},
                        {"final_x_m", run.sim.CentrePosition_W()[0]}};
  return run.Finish(run.sim.CentrePosition_W()[0] > end);
}

}  // namespace

ProfileTerrain CliffTerrain() {
  const double incline_start = 1.0, platform_height = 0.5;
  const double incline_end = incline_start + platform_height / std::tan(10 * kDegToRad);
  return ProfileTerrain({{incline_start, 0.0}, {incline_end, platform_height}, {6.0, platform_height}, {6.0, 0.0}});
}

namespace {

ScenarioResult Cliff(const SimulatorParams& params, unsigned seed, const LogSink& log) {
  const ProfileTerrain ground = CliffTerrain();
  InitialState init;
  Run run(params, ground, init, seed, "cliff", log);
  enum Phase { kRollUp, kClimbOut, kCross, kLand, kRollOn, kDone } phase = kRollUp;
  const double takeoff_x = 5.3, landing_x = 8.0, air_height = 1.5, speed = 0.5, accel = 0.5;
  Vec3<double> hover_point, cross_end;
  double phase_start = 0;
  Rms air_error, wheel_speed;
  const double limit_s = 90;
  while (phase != kDone && run.sim.time_s() < limit_s && !run.sim.crashed()) {
    const double t = run.sim.time_s();
    Reference ref;
    switch (phase) {
      case kRollUp:
        ref = WheelRef(speed * std::min(1.0, t), 0);
        if (t > 3) wheel_speed.Add(run.sim.ForwardSpeed() - speed);
        if (run.sim.CentrePosition_W()[0] >= takeoff_x) {
          phase = kClimbOut;
          const Vec3<double> c = run.sim.ComPosition_W();
          hover_point = Vec3<double>(c[0], c[1], air_height);
        }
        break;
      case kClimbOut:
        ref.locomotion = Locomotion::kAir;
        ref.air.p_W = hover_point;
        if (run.sim.mode() == Mode::kAir && std::abs(run.sim.ComPosition_W()[2] - air_height) < 0.05) {
          phase = kCross;
          phase_start = t;
          cross_end = Vec3<double>(landing_x, hover_point[1], air_height);
        }
        break;
      case kCross:
        ref.locomotion = Locomotion::kAir;
        ref.air = LineReference(hover_point, cross_end, speed, accel, t - phase_start, 0);
        air_error.Add((run.sim.ComPosition_W() - ref.air.p_W).norm());
        if (t - phase_start > LineDuration(hover_point, cross_end, speed, accel) + 1.0) phase = kLand;
        break;
      case kLand:
        ref = WheelRef(0, 0);
        if (run.sim.mode() == Mode::kWheel) {
          phase = kRollOn;
          phase_start = t;
        }
        break;
      case kRollOn:
        ref = WheelRef(t - phase_start < 5 ? speed * std::min(1.0, (t - phase_start) / 1.0) : 0.0, 0);
        if (t - phase_start > 2 && t - phase_start < 5) wheel_speed.Add(run.sim.ForwardSpeed() - speed);
        if (t - phase_start > 7) phase = kDone;
        break;
      case kDone:
        break;
    }
    run.Step(ref);
  }
  run.result.metrics = {{"air_position_rmse_m", air_error.Value()},
                        {"wheel_speed_rmse_mps", wheel_speed.Value()},
                        {"touchdown_speed_mps", run.sim.touchdown_speed_mps()},
                        {"final_x_m", run.sim.CentrePosition_W()[0]}};
  return run.Finish(phase == kDone);
}

}  // namespace

const std::vector<ScenarioInfo>& Scenarios() {
  static const std::vector<ScenarioInfo> list = {
      {"hover", "hold position 1 m up for 10 s"},
      {"circle", "roll at 0.5 m/s on a 1 m radius circle for 60 s (paper IV-A, ground power)"},
      {"fly", "fly 15 m straight at 0.5 m/s, 1.5 m up (paper IV-A, aerial power)"},
      {"climb", "roll at 0.5 m/s up a 10 degree incline onto a 1 m platform (paper IV-C)"},
      {"cliff", "roll up a 10 degree incline, take off, fly over a 0.5 m cliff, land, roll on (paper IV-C)"},
  };
  return list;
}

ScenarioResult RunScenario(const std::string& name, const robot::Robot& robot, unsigned seed, const LogSink& log) {
  using Scenario = ScenarioResult (*)(const SimulatorParams&, unsigned, const LogSink&);
  const std::pair<const char*, Scenario> scenarios[] = {
      {"hover", Hover}, {"circle", Circle}, {"fly", Fly}, {"climb", Climb}, {"cliff", Cliff}};
  for (const auto& [scenario, run] : scenarios) {
    if (name == scenario) return run(SimulatorParamsFromRobot(robot), seed, log);
  }
  throw std::invalid_argument("unknown scenario '" + name + "'");
}

}  // namespace capsule::control
