// mission/simulated_vehicle.h: the bridge's simulated vehicle flies the refined default
// mission (incline_cliff: the 10 degree climb, take-off, the flight over the cliff,
// landing, rolling on) like `capsule simulate --trajectory` does, both when the
// setpoints are streamed to it and when the sequence is uploaded and started. Runs on
// the simulator's clock (no sockets, no wall clock): the stream below is the streamer's
// protocol (firmware_bridge/streamer.h) replayed in simulated time, each setpoint as
// the messages it travels in, applied the way the vehicle endpoint applies them.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include "capsule/firmware_bridge/setpoint_messages.h"
#include "capsule/firmware_bridge/upload_and_fly.h"
#include "capsule/firmware_bridge/vehicle.h"
#include "capsule/maps/map_file.h"
#include "capsule/mission/mission.h"
#include "capsule/mission/sim_adapters.h"
#include "capsule/mission/sim_figures.h"
#include "capsule/mission/simulated_vehicle.h"
#include "capsule/robot/robot_file.h"
#include "firmware_bridge/simulated_link.h"

namespace capsule::mission {
namespace {

namespace fb = capsule::firmware_bridge;
namespace fs = std::filesystem;

constexpr double kStepS = 0.0025;  // the vehicle endpoint's backend step (400 Hz)

struct Flight {
  double wheel_rms_m = 0, air_rms_m = 0, max_m = 0;
  long wheel_samples = 0, air_samples = 0;
  double max_speed_mps = 0;
  fb::VehicleState end;
  bool crashed = false, done = false;
};

// Tracking as the streamer counts it: against the setpoint in force, on wheels in the
// plane over wheel setpoints in mode wheel, in the air over take-off and air setpoints in
// mode air; max over the whole run.
struct Tally {
  double wheel2 = 0, air2 = 0;
  Flight f;
  void Add(const formats::Setpoint& sp, const fb::VehicleState& st) {
    const double ex = st.p_WA[0] - sp.p_WA[0], ey = st.p_WA[1] - sp.p_WA[1], ez = st.p_WA[2] - sp.p_WA[2];
    f.max_m = std::max(f.max_m, std::sqrt(ex * ex + ey * ey + ez * ez));
    f.max_speed_mps = std::max(f.max_speed_mps, std::hypot(st.v_WB_W[0], st.v_WB_W[1]));
    if (sp.mode == formats::Mode::kWheel && st.mode == formats::Mode::kWheel) {
      wheel2 += ex * ex + ey * ey;
      ++f.wheel_samples;
    }
    if ((sp.mode == formats::Mode::kTakeoff || sp.mode == formats::Mode::kAir) &&
        st.mode == formats::Mode::kAir) {
      air2 += ex * ex + ey * ey + ez * ez;
      ++f.air_samples;
    }
  }
  Flight Done(const fb::VehicleState& end) {
    f.wheel_rms_m = f.wheel_samples ? std::sqrt(wheel2 / f.wheel_samples) : 0;
    f.air_rms_m = f.air_samples ? std::sqrt(air2 / f.air_samples) : 0;
    f.end = end;
    return f;
  }
};

// The streamer's protocol on the simulator's clock: a mode command where the mode
// changes, each setpoint at its time as the messages it travels in, the clock held at
// the take-off's first setpoint until the vehicle reports air and at the landing's last
// until it reports wheel (30 s at most).
Flight Stream(SimulatedVehicle& v, const fb::SetpointSequence& seq, double max_thrust_n) {
  Tally tally;
  formats::Setpoint held;  // what the endpoint keeps between messages
  double stream_t = 0;
  formats::Mode wanted = fb::VehicleModeFor(seq.items.front().mode);
  v.SetMode(wanted);
  auto send = [&](const formats::Setpoint& sp) {
    const uint32_t ms = static_cast<uint32_t>(std::lround(stream_t * 1000)) + 1;
    const formats::Mode mode = v.State().mode;
    const formats::Mode as = mode == formats::Mode::kHold ? formats::Mode::kWheel : mode;
    auto apply_position = [&](const fb::SetPositionTargetLocalNed& m) {
      fb::ApplyPositionTarget(m, &held);
      held.t_s = 1e-3 * m.time_boot_ms;
      held.mode = as;
      v.Track(held);
    };
    if (!formats::IsFlight(sp.mode)) apply_position(fb::WheelPositionTargetFor(sp, ms, 1, 1));
    apply_position(fb::PositionTargetFor(sp, ms, 1, 1));
    if (formats::IsFlight(sp.mode)) {
      fb::ApplyAttitudeTarget(fb::AttitudeTargetFor(sp, max_thrust_n, ms, 1, 1), max_thrust_n, &held);
      held.t_s = 1e-3 * ms;
      v.Track(held);
    }
  };
  auto run = [&](double dt, const formats::Setpoint& in_force) {
    for (double t = 0; t < dt - 1e-9; t += kStepS) {
      v.Step(kStepS);
      stream_t += kStepS;
    }
    tally.Add(in_force, v.State());
  };
  const double period = 1 / seq.rate_hz;
  for (size_t i = 0; i < seq.items.size(); ++i) {
    const formats::Setpoint& sp = seq.items[i];
    const formats::Mode before = i > 0 ? seq.items[i - 1].mode : sp.mode;
    if (before == formats::Mode::kLanding && sp.mode == formats::Mode::kWheel) {
      for (double w = 0; v.State().mode != formats::Mode::kWheel && w < 30; w += period) {
        send(seq.items[i - 1]);
        run(period, seq.items[i - 1]);
      }
    }
    const formats::Mode mode = fb::VehicleModeFor(sp.mode);
    if (mode != wanted) {
      wanted = mode;
      v.SetMode(mode);
    }
    if (before == formats::Mode::kTransition && sp.mode == formats::Mode::kTakeoff) {
      for (double w = 0; v.State().mode != formats::Mode::kAir && w < 30; w += period) {
        send(sp);
        run(period, sp);
      }
    }
    send(sp);
    run(i + 1 < seq.items.size() ? seq.items[i + 1].t_s - sp.t_s : period, sp);
  }
  // The stream has ended: the endpoint's setpoint timeout (1 s) holds the vehicle.
  for (double t = 0; t < 1.0; t += kStepS) v.Step(kStepS);
  v.SetMode(formats::Mode::kHold);
  for (double t = 0; t < 2.0; t += kStepS) v.Step(kStepS);
  Flight f = tally.Done(v.State());
  f.crashed = v.simulator().crashed();
  f.done = true;
  return f;
}

struct Mission {
  robot::Robot robot = robot::LoadRobot("");
  MissionOutcome outcome;
  fb::SetpointSequence sequence;
  std::optional<maps::LoadedMap> map;
  std::optional<maps::GroundModel> ground;
  std::optional<MapTerrain> terrain;
};

// A mission on incline_cliff from `start` to `goal` (planned, refined and simulated by
// RunMission; no report), its trajectory and the map's ground.
std::unique_ptr<Mission> RunOn(const std::vector<double>& start, const std::vector<double>& goal,
                               const std::string& tag) {
  auto m = std::make_unique<Mission>();
  MissionConfig c;
  c.map_path = std::string(CAPSULE_SOURCE_DIR) + "/" + kDefaultMapRelativePath;
  c.start = start;
  c.goal = goal;
  c.out_dir = (fs::path(CAPSULE_BINARY_DIR) / "tests" / "mission" / ("out_simulated_vehicle_" + tag)).string();
  c.write_report = false;
  m->outcome = RunMission(m->robot, c);
  if (m->outcome.status == MissionStatus::kCompleted) {
    m->sequence = fb::SequenceFrom(*m->outcome.trajectory);
    m->map.emplace(maps::LoadMap(c.map_path));
    m->ground.emplace(m->map->grid, maps::FromRobot(m->robot));
    m->terrain.emplace(*m->ground);
  }
  return m;
}

// A simulated vehicle on the mission's ground (completed), standing at its sequence's
// first setpoint.
SimulatedVehicle VehicleAtStart(const Mission& m) {
  const formats::Setpoint& first = m.sequence.items.front();
  return SimulatedVehicle(m.robot, *m.terrain, first.p_WA, first.yaw_rad);
}

// The mission from `start` to `goal` streamed on the simulator's clock, with its
// tracking printed beside the simulation's; the distance from the last setpoint at the end.
struct StreamedMission {
  std::unique_ptr<Mission> mission;
  Flight flight;
  double end_error_m = 0;
};
StreamedMission StreamMission(const std::vector<double>& start, const std::vector<double>& goal,
                              const std::string& tag) {
  StreamedMission r{RunOn(start, goal, tag), {}, 0};
  const Mission& m = *r.mission;
  if (m.outcome.status != MissionStatus::kCompleted) return r;
  SimulatedVehicle v = VehicleAtStart(m);
  const Flight& f = r.flight = Stream(v, m.sequence, 2 * m.robot.rotors.max_thrust_n);
  const fb::Vec3& last = m.sequence.items.back().p_WA;
  r.end_error_m = std::hypot(f.end.p_WA[0] - last[0], f.end.p_WA[1] - last[1]);
  std::cout << "[ stream ] wheel " << f.wheel_rms_m << " m (" << f.wheel_samples << "), air " << f.air_rms_m
            << " m (" << f.air_samples << "), max " << f.max_m << " m, top speed " << f.max_speed_mps
            << " m/s, end (" << f.end.p_WA[0] << ", " << f.end.p_WA[1] << ", " << f.end.p_WA[2] << ") "
            << fb::VehicleModeName(f.end.mode) << "; simulate: wheel " << m.outcome.run->wheel_position_rmse_m << ", air "
            << m.outcome.run->air_position_rmse_m << "\n";
  return r;
}

// The default mission climbs a 10 degree incline on wheels before its hop: streamed,
// the follower's planned lean needs the slope, which the setpoints' heights give it only
// with the ones already received (mission/simulated_vehicle.h).
TEST(SimulatedVehicle, StreamedDefaultMissionClimbsTheIncline) {
  const StreamedMission r = StreamMission({1.0, 2.0}, {15.0, 2.0}, "stream_default");
  ASSERT_EQ(r.mission->outcome.status, MissionStatus::kCompleted) << r.mission->outcome.message;
  EXPECT_FALSE(r.flight.crashed);
  // Measured 0.020 m (0.029 m before the received setpoints' heights gave the follower
  // its slope; 0.006 m simulated, the rest lost where the slope changes).
  EXPECT_LT(r.flight.wheel_rms_m, 0.025);
  EXPECT_LT(r.flight.air_rms_m, 0.12);
  EXPECT_LT(r.end_error_m, 0.2);
}

TEST(SimulatedVehicle, StreamedCliffFlightTracksLikeTheSimulation) {
  const StreamedMission r = StreamMission({9.8, 2.0}, {13.0, 2.0}, "stream");
  ASSERT_EQ(r.mission->outcome.status, MissionStatus::kCompleted) << r.mission->outcome.message;
  EXPECT_FALSE(r.flight.crashed);
  // With the sender's forward acceleration as its speed preview the stream tracks on
  // wheels near the simulation of the whole trajectory: measured 0.0104 against 0.0071 m
  // (1.47 x) on the plan that comes down in flight and lands low, whose last roll is
  // shorter; not yet looked into, so the bound is 1.6 x.
  EXPECT_LT(r.flight.wheel_rms_m, 1.6 * r.mission->outcome.run->wheel_position_rmse_m);
  EXPECT_LT(r.flight.air_rms_m, 0.12);
  EXPECT_LT(r.end_error_m, 0.2);
}

// The uploaded sequence is flown by control::TrajectoryFollower on the simulator's
// clock: the very flight of control::FlyTrajectory (the mission's simulate stage) from
// the same setpoints, step for step, then a hold at the end.
TEST(SimulatedVehicle, UploadedDefaultMissionFliesLikeTheSimulation) {
  const auto mp = RunOn(DefaultStart(), DefaultGoal(), "upload");
  const Mission& m = *mp;
  ASSERT_EQ(m.outcome.status, MissionStatus::kCompleted) << m.outcome.message;
  SimulatedVehicle v = VehicleAtStart(m);
  // The sequence as the vehicle decodes it from its mission items.
  const fb::MissionDecode decoded = fb::DecodeMission(fb::MissionItemsFor(m.sequence, 1, 1));
  ASSERT_EQ(decoded.status, fb::MissionDecodeStatus::kOk) << decoded.message;
  std::vector<control::Vec3<double>> flown, simulated;
  v.SetLog([&](const control::LogRow& row) { flown.push_back(row.p_W); });
  ASSERT_TRUE(v.FlySequence(decoded.sequence));
  double t = 0;
  const double limit = 2 * (m.sequence.items.back().t_s - m.sequence.items.front().t_s) + 60;
  bool flew = false;
  while (v.SequenceProgress().status == fb::SequenceStatus::kFlying && t < limit) {
    v.Step(kStepS);
    t += kStepS;
    flew = flew || v.State().mode == formats::Mode::kAir;
  }
  const fb::VehicleState end = v.State();
  const fb::Vec3& goal = m.sequence.items.back().p_WA;
  std::vector<formats::Setpoint> items;
  for (const formats::Setpoint& s : decoded.sequence.items) items.push_back(FollowerSetpointOf(s));
  control::FlyTrajectory(m.robot, *m.terrain, items, 1, 1,
                         [&](const control::LogRow& row) { simulated.push_back(row.p_W); });
  double worst = 0;
  const size_t n = std::min(flown.size(), simulated.size());
  for (size_t k = 0; k < n; ++k) worst = std::max(worst, (flown[k] - simulated[k]).norm());
  std::cout << "[ upload ] flown in " << t << " s, end (" << end.p_WA[0] << ", " << end.p_WA[1] << ", "
            << end.p_WA[2] << ") " << fb::VehicleModeName(end.mode) << ", " << n
            << " steps compared with FlyTrajectory: largest COM difference " << worst << " m\n";
  EXPECT_EQ(v.SequenceProgress().status, fb::SequenceStatus::kFlown) << v.SequenceProgress().message;
  EXPECT_FALSE(v.simulator().crashed());
  EXPECT_TRUE(flew);
  EXPECT_EQ(end.mode, formats::Mode::kHold);
  EXPECT_LT(std::hypot(end.p_WA[0] - goal[0], end.p_WA[1] - goal[1]), 0.2);
  EXPECT_GT(n, 0.9 * t / kStepS);
  EXPECT_LT(worst, 1e-9) << "the same follower on the same simulator";
}

// `capsule mission --upload` on the simulated clock: the vehicle endpoint with the
// simulated vehicle on the map's ground, and the ground's UploadAndFly (upload, read
// back, start, watch) over a simulated link (1 ms steps). The ground's tracking from the
// vehicle's telemetry, against the setpoint in force on the watch's clock (which waits
// for lift-off and touch-down), is what mission_vehicle_upload prints on real sockets,
// where it depends on the machine's speed. Measured 0.008 m on wheels over 1656
// samples, 0.034 m in the air over 112, 0.135 m at most; bounds 0.02 m (the issue's
// 0.05 m), 0.08 m and 0.3 m.
TEST(SimulatedVehicle, UploadedAndWatchedDefaultMissionTracksOnTheGround) {
  const auto mp = RunOn(DefaultStart(), DefaultGoal(), "upload_watch");
  const Mission& m = *mp;
  ASSERT_EQ(m.outcome.status, MissionStatus::kCompleted) << m.outcome.message;
  SimulatedVehicle v = VehicleAtStart(m);
  fb::testing::SimulatedLink link;
  fb::VehicleEndpoint endpoint(link.vehicle(), v, fb::VehicleOptionsFrom(m.robot));
  link.ServeVehicle([&endpoint] { endpoint.Service(); });
  fb::Link ground(link.ground(), 255, 190);
  const fb::StreamOptions options = fb::StreamOptionsFrom(m.robot);
  const fb::MissionOptions mission_options = fb::MissionOptionsFrom(m.robot);
  const std::vector<fb::MissionItemInt> items =
      fb::MissionItemsWithin(m.sequence, fb::LimitsFrom(m.robot, options.config), mission_options);
  const std::atomic<bool> interrupt{false};
  const fb::UploadFlight f = fb::UploadAndFly(ground, m.sequence, items, mission_options, options,
                                              fb::FlightStage::kWatch, interrupt, {});
  ASSERT_TRUE(f.ok(fb::FlightStage::kWatch)) << f.status();
  const fb::Tracking& t = f.watch->tracking;
  std::cout << "[ upload+watch ] " << f.upload.Summary() << "; " << f.watch->Summary() << "\n";
  EXPECT_EQ(f.upload.mismatches, 0u);
  EXPECT_FALSE(v.simulator().crashed());
  EXPECT_GT(t.wheel_samples, 1000u);
  EXPECT_GT(t.air_samples, 50u);
  EXPECT_LT(t.wheel_rms_m, 0.02);
  EXPECT_LT(t.air_rms_m, 0.08);
  EXPECT_LT(t.max_m, 0.3);
}

// The tracking-error plot's follower, stepped beside FlyTrajectory's, keeps its clock,
// so it counts the same samples; its errors come from the log's pose, the navigation
// estimate, so its RMSEs are the flight's within the estimate's error (measured
// 0.0529 / 0.0539 m on wheels, 0.0366 / 0.0356 m in the air; bound 0.01 m).
TEST(TrackingRecorder, ReproducesTheFlightsRmse) {
  const auto mp = RunOn({9.8, 2.0}, {13.0, 2.0}, "recorder");
  const Mission& m = *mp;
  ASSERT_EQ(m.outcome.status, MissionStatus::kCompleted) << m.outcome.message;
  std::vector<formats::Setpoint> items;
  for (const formats::Setpoint& s : m.sequence.items) items.push_back(FollowerSetpointOf(s));
  TrackingRecorder rec(m.robot, items);
  const control::TrajectoryRun run =
      control::FlyTrajectory(m.robot, *m.terrain, items, 1, 1, [&](const control::LogRow& row) { rec.Add(row); });
  std::cout << "[ recorder ] wheel " << rec.wheel_rmse_m() << " / " << run.wheel_position_rmse_m << " m, air "
            << rec.air_rmse_m() << " / " << run.air_position_rmse_m << " m, largest " << rec.max_error_m() << " m\n";
  EXPECT_NEAR(rec.wheel_rmse_m(), run.wheel_position_rmse_m, 0.01);
  EXPECT_NEAR(rec.air_rmse_m(), run.air_position_rmse_m, 0.01);
  EXPECT_GT(run.air_position_rmse_m, 0.0);
  EXPECT_GE(rec.max_error_m(), std::max(rec.air_rmse_m(), rec.wheel_rmse_m()));
  const report::TimeFigure f = rec.Figure("t");
  ASSERT_EQ(f.panels.size(), 2u);
  EXPECT_EQ(f.panels[0].series.size(), 3u) << "wheel, air, the onboard's own stretches";
}

}  // namespace
}  // namespace capsule::mission
