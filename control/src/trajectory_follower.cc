#include "capsule/control/trajectory_follower.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "capsule/dynamics/centre.h"

namespace capsule::control {

using formats::Mode;

namespace {

constexpr double kAlongGain = 0.8;    // 1/s
constexpr double kMaxCorrectionMps = 0.15;  // the along-track correction's share of the speed command
constexpr double kHeadingGain = 2.0;  // 1/s
constexpr double kLateralGain = 2.0;  // rad/(m s)
constexpr double kFeedForwardLeadS = 0.15;  // the lean and rolling fed forward are read this far ahead
constexpr double kSlopeWindowM = 1.0;       // travel over which the setpoints' heights give the slope
constexpr double kMaxSpeedMps = 0.8;  // forward speed command, under the servos' 0.98 m/s

std::vector<formats::Setpoint> CheckedSetpoints(std::vector<formats::Setpoint> setpoints) {
  if (setpoints.empty()) throw std::invalid_argument("trajectory follower: no setpoints");
  for (size_t i = 1; i < setpoints.size(); ++i) {
    if (!(setpoints[i].t_s > setpoints[i - 1].t_s)) throw std::invalid_argument("trajectory follower: setpoint times must increase");
  }
  return setpoints;
}

}  // namespace

TrajectoryFollower::TrajectoryFollower(const robot::Robot& robot, std::vector<formats::Setpoint> setpoints)
    : TrajectoryFollower(FollowerParamsFromRobot(robot), std::move(setpoints)) {}

TrajectoryFollower::TrajectoryFollower(const FollowerParams& params, std::vector<formats::Setpoint> setpoints)
    : params_(params), setpoints_(CheckedSetpoints(std::move(setpoints))), clock_(setpoints_, 0.0) {
  // The start of the take-off each transition setpoint leads to.
  takeoff_start_s_.assign(setpoints_.size(), setpoints_.back().t_s);
  for (size_t k = setpoints_.size(); k-- > 0;) {
    if (setpoints_[k].mode == Mode::kTakeoff) {
      takeoff_start_s_[k] = setpoints_[k].t_s;
    } else if (k + 1 < setpoints_.size()) {
      takeoff_start_s_[k] = takeoff_start_s_[k + 1];
    }
  }
  // The slope under each wheel setpoint from the setpoints' heights: the line fitted to
  // them over kSlopeWindowM of travel centred on it, within its run of wheel setpoints
  // (at rest or crawling, the window reaches further in time).
  std::vector<double> slope(setpoints_.size(), 0.0);
  size_t begin = 0;
  while (begin < setpoints_.size()) {
    if (setpoints_[begin].mode != Mode::kWheel) {
      ++begin;
      continue;
    }
    size_t end = begin;
    while (end < setpoints_.size() && setpoints_[end].mode == Mode::kWheel) ++end;
    std::vector<double> arc(end - begin, 0.0);
    for (size_t k = begin + 1; k < end; ++k) {
      arc[k - begin] = arc[k - begin - 1] + (setpoints_[k].p_WA - setpoints_[k - 1].p_WA).head<2>().norm();
    }
    // Least squares over the window: the heights of grid-made plans rise in steps.
    const size_t n = end - begin;
    std::vector<double> sum_s(n + 1, 0.0), sum_z(n + 1, 0.0), sum_ss(n + 1, 0.0), sum_sz(n + 1, 0.0);
    for (size_t k = 0; k < n; ++k) {
      const double sk = arc[k], zk = setpoints_[begin + k].p_WA[2];
      sum_s[k + 1] = sum_s[k] + sk, sum_z[k + 1] = sum_z[k] + zk;
      sum_ss[k + 1] = sum_ss[k] + sk * sk, sum_sz[k + 1] = sum_sz[k] + sk * zk;
    }
    for (size_t k = 0; k < n; ++k) {
      const size_t a = static_cast<size_t>(std::lower_bound(arc.begin(), arc.end(), arc[k] - kSlopeWindowM / 2) - arc.begin());
      const size_t b = static_cast<size_t>(std::upper_bound(arc.begin(), arc.end(), arc[k] + kSlopeWindowM / 2) - arc.begin());
      const double m = static_cast<double>(b - a);
      const double mean_s = (sum_s[b] - sum_s[a]) / m, mean_z = (sum_z[b] - sum_z[a]) / m;
      const double var = (sum_ss[b] - sum_ss[a]) / m - mean_s * mean_s;
      const double cov = (sum_sz[b] - sum_sz[a]) / m - mean_s * mean_z;
      if (arc[b - 1] - arc[a] > 0.05 && var > 0) slope[begin + k] = std::atan(cov / var);
    }
    begin = end;
  }
  // The lean each wheel setpoint asks for (its slope, the acceleration between its
  // neighbours, its speed), relative to standing on flat ground, which the cascade's
  // integrators hold already: computed here once, not at every control step.
  auto speed = [&](size_t k) { return setpoints_[k].mode == Mode::kWheel ? setpoints_[k].forward_speed_mps : 0.0; };
  const double flat = BalancePitch(params_.wheel, 0, 0, 0);
  lean_rad_.assign(setpoints_.size(), 0.0);
  for (size_t i = 0; i < setpoints_.size(); ++i) {
    if (setpoints_[i].mode != Mode::kWheel) continue;
    const size_t a = i > 0 ? i - 1 : i, b = std::min(i + 1, setpoints_.size() - 1);
    const double accel = b > a ? (speed(b) - speed(a)) / (setpoints_[b].t_s - setpoints_[a].t_s) : 0.0;
    lean_rad_[i] = BalancePitch(params_.wheel, slope[i], accel, setpoints_[i].forward_speed_mps) - flat;
  }
}

WheelFeedForward TrajectoryFollower::FeedForwardAt(double tau) const {
  const size_t i = clock_.IndexAt(tau + kFeedForwardLeadS);
  const formats::Setpoint& sp = setpoints_[i];
  if (sp.mode != Mode::kWheel) return {};
  WheelFeedForward ff;
  ff.pitch_rad = lean_rad_[i];
  ff.wheel_speed_rad_s = sp.forward_speed_mps / params_.wheel.wheel_radius_m;
  return ff;
}

FollowerOutput TrajectoryFollower::Update(double dt_s, const FollowerState& state) {
  FollowerOutput out;
  if (started_) out.clock_running = clock_.Advance(dt_s, state.onboard_mode);
  started_ = true;
  const double tau_s = clock_.t_s();
  out.finished = clock_.finished();
  const size_t i = clock_.index();
  const formats::Setpoint& sp = setpoints_[i];
  out.setpoint = &sp;
  Reference& ref = out.reference;
  if (sp.mode == Mode::kWheel) {
    ref.locomotion = Locomotion::kWheel;
    const Vec2<double> heading(std::cos(sp.yaw_rad), std::sin(sp.yaw_rad));
    const Vec2<double> e = (sp.p_WA - state.centre_W).head<2>();
    const double along = heading.dot(e);
    const double lateral = heading[0] * e[1] - heading[1] * e[0];
    const double heading_error = dynamics::WrapAngle(sp.yaw_rad - state.yaw_rad);
    const double direction = sp.forward_speed_mps >= 0 ? 1.0 : -1.0;
    const double correction = std::clamp(kAlongGain * along, -kMaxCorrectionMps, kMaxCorrectionMps);
    ref.forward_speed_mps = std::clamp(sp.forward_speed_mps + correction, -kMaxSpeedMps, kMaxSpeedMps);
    ref.yaw_rate_rad_s = sp.yaw_rate_rad_s + kHeadingGain * heading_error + kLateralGain * lateral * direction;
    ref.wheel_feed_forward = FeedForwardAt(tau_s);
    return out;
  }
  // Transition, take-off, air, landing: the aerial reference of the setpoint.
  ref.locomotion = sp.mode == Mode::kLanding ? Locomotion::kWheel : Locomotion::kAir;
  // The trajectory's hold before a take-off is planning.takeoff_align_s at idle, then
  // planning.takeoff_spinup_s at hover power: an onboard that has aligned sooner waits
  // aligned on the ground until the spin-up's share of the hold begins.
  if (sp.mode == Mode::kTransition) {
    ref.hold_takeoff = tau_s < takeoff_start_s_[i] - params_.takeoff_spinup_s;
  }
  const Vec4<double> q = sp.q_WB.normalized();
  const dynamics::Mat3<double> R = dynamics::RotationFromQuaternion(q);
  ref.air.p_W = dynamics::ComFromCentre(params_.aerial, sp.p_WA, R);
  ref.air.v_W = sp.v_W;
  ref.air.yaw_rad = sp.yaw_rad;
  const formats::Setpoint& next = setpoints_[std::min(i + 1, setpoints_.size() - 1)];
  if (formats::IsFlight(sp.mode) && formats::IsFlight(next.mode) && next.t_s > sp.t_s) {
    ref.air.a_W = (next.v_W - sp.v_W) / (next.t_s - sp.t_s);
  }
  if (formats::IsFlight(sp.mode)) ref.air.attitude = AttitudeFeedForward{q, sp.thrust_n, sp.w_WB_B};
  return out;
}

TrajectoryRun FlyTrajectory(const robot::Robot& robot, const Terrain& terrain, const std::vector<formats::Setpoint>& setpoints,
                            int segment_count, unsigned seed, const std::function<void(const LogRow&)>& log) {
  return FlyTrajectory(SimulatorParamsFromRobot(robot), FollowerParamsFromRobot(robot), terrain, setpoints, segment_count,
                       seed, log);
}

TrajectoryRun FlyTrajectory(const SimulatorParams& sim_params, const FollowerParams& follower_params, const Terrain& terrain,
                            const std::vector<formats::Setpoint>& setpoints, int segment_count, unsigned seed,
                            const std::function<void(const LogRow&)>& log) {
  TrajectoryFollower follower(follower_params, setpoints);
  const formats::Setpoint& first = setpoints.front();
  InitialState init;
  // A trajectory that begins with a take-off's hold (transition) begins on the wheels,
  // where the onboard's transition runs.
  const bool on_ground = first.mode == Mode::kWheel || first.mode == Mode::kTransition;
  init.mode = on_ground ? Mode::kWheel : Mode::kAir;
  init.yaw_rad = first.yaw_rad;
  if (on_ground) {
    init.p_WA = first.p_WA;
  } else {
    // In the air the simulator starts hovering, level at the first yaw, from its COM:
    // the COM that puts the centre at the first setpoint's centre.
    const dynamics::Mat3<double> level =
        dynamics::RotationFromQuaternion(dynamics::QuaternionFromYawPitchRoll(first.yaw_rad, 0.0, 0.0));
    init.p_WB = dynamics::ComFromCentre(follower_params.aerial, first.p_WA, level);
  }
  Simulator sim(sim_params, terrain, init, seed);
  struct Tally {
    double sq = 0;
    long n = 0;
  };
  std::vector<Tally> seg(static_cast<size_t>(segment_count));
  TrajectoryRun run;
  run.segments.resize(static_cast<size_t>(segment_count));
  Tally air, wheel;
  const double limit_s = 2 * (setpoints.back().t_s - setpoints.front().t_s) + 60;
  double after_end_s = 0;
  while (sim.time_s() < limit_s && !sim.crashed() && after_end_s < 1.0) {
    FollowerState st;
    st.onboard_mode = sim.mode();
    st.centre_W = sim.EstimatedCentre_W();  // what the onboard knows, not the truth
    st.yaw_rad = dynamics::YawPitchRollFromQuaternion(sim.navigation().q_WB)[0];
    const FollowerOutput out = follower.Update(sim.dt_s(), st);
    const SimEvent event = sim.Step(out.reference);
    if (event != SimEvent::kNone) run.events.emplace_back(sim.time_s(), EventText(event, sim));
    if (log) log(sim.last_row());
    const formats::Setpoint& sp = *out.setpoint;
    const size_t si = static_cast<size_t>(std::clamp(sp.segment, 0, segment_count - 1));
    run.segments[si].energy_j += sim.last_row().power_w * sim.dt_s();
    const bool air_item = sp.mode == Mode::kTakeoff || sp.mode == Mode::kAir;
    if (out.clock_running && air_item && sim.mode() == Mode::kAir) {
      const double e2 = (sim.CentrePosition_W() - sp.p_WA).squaredNorm();
      seg[si].sq += e2, ++seg[si].n, air.sq += e2, ++air.n;
    }
    if (out.clock_running && sp.mode == Mode::kWheel && sim.mode() == Mode::kWheel) {
      const double e2 = (sim.CentrePosition_W() - sp.p_WA).head<2>().squaredNorm();
      seg[si].sq += e2, ++seg[si].n, wheel.sq += e2, ++wheel.n;
    }
    run.completed = out.finished;
    if (out.finished) after_end_s += sim.dt_s();
  }
  auto rmse = [](const Tally& t) { return t.n ? std::sqrt(t.sq / t.n) : 0.0; };
  for (size_t i = 0; i < seg.size(); ++i) {
    run.segments[i].position_rmse_m = rmse(seg[i]);
    run.segments[i].samples = seg[i].n;
    run.energy_j += run.segments[i].energy_j;
  }
  run.air_position_rmse_m = rmse(air);
  run.wheel_position_rmse_m = rmse(wheel);
  bool finite = std::isfinite(run.air_position_rmse_m) && std::isfinite(run.wheel_position_rmse_m);
  for (const SegmentTracking& s : run.segments) finite = finite && std::isfinite(s.position_rmse_m);
  run.tracking_undefined_reason = UndefinedTrackingReason(sim, finite);
  run.crashed = sim.crashed();
  run.crash_reason = sim.crash_reason();
  run.duration_s = sim.time_s();
  run.final_p_WA = sim.CentrePosition_W();
  return run;
}

}  // namespace capsule::control
