#include "capsule/firmware_bridge/vehicle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "capsule/firmware_bridge/setpoint_messages.h"

namespace capsule::firmware_bridge {

using formats::Mode;

namespace {

constexpr double kMaxCatchUpS = 0.5;  // backend time made up after a stall (the simulator: ~1 ms of CPU)
constexpr double kMaxPollS = 0.005;   // the serving loop's longest wait for a frame

MissionServerOptions MissionServerOptionsOf(const VehicleOptions& o) {
  MissionServerOptions m;
  m.system_id = o.system_id;
  m.timeout_s = o.bridge.mission_timeout_s;
  m.retries = o.mission_retries;
  m.max_items = o.max_mission_items;
  return m;
}

Attitude AttitudeOf(const VehicleState& st, uint32_t boot_ms) {
  const Vec3 rpy = QuatToEulerZyx(WorldBodyToNedFrd(st.q_WB));
  const Vec3 w = BodyFluToFrd(st.w_WB_B);
  Attitude a;
  a.time_boot_ms = boot_ms;
  ToFloats(rpy, &a.roll, &a.pitch, &a.yaw);
  ToFloats(w, &a.rollspeed, &a.pitchspeed, &a.yawspeed);
  return a;
}

LocalPositionNed LocalPositionOf(const VehicleState& st, uint32_t boot_ms) {
  const Vec3 p = WorldToNed(st.p_WA), v = WorldToNed(st.v_WB_W);
  LocalPositionNed l;
  l.time_boot_ms = boot_ms;
  ToFloats(p, &l.x, &l.y, &l.z);
  ToFloats(v, &l.vx, &l.vy, &l.vz);
  return l;
}

// Landing, the vehicle descends by itself but still takes (and echoes) the stream.
bool AcceptsSetpoints(Mode mode) {
  return mode == Mode::kWheel || mode == Mode::kTransition || mode == Mode::kAir || mode == Mode::kLanding;
}

}  // namespace

VehicleOptions VehicleOptionsFrom(const robot::Robot& robot) {
  VehicleOptions o(BridgeConfigFrom(robot));
  o.max_total_thrust_n = 2 * robot.rotors.max_thrust_n;
  o.max_start_offset_m = robot.bridge.max_setpoint_jump_m;
  return o;
}

VehicleEndpoint::VehicleEndpoint(Transport& transport, VehicleBackend& backend, const VehicleOptions& options)
    : link_(transport, options.system_id, options.component_id),
      backend_(backend),
      options_(options),
      missions_(link_, MissionServerOptionsOf(options)),
      boot_s_(link_.Now()) {
  if (options.signing_key) link_.UseSigningKey(*options.signing_key, 0);
  last_step_s_ = boot_s_;
}

VehicleStats VehicleEndpoint::stats() const {
  VehicleStats s = stats_;
  s.missions_received = missions_.missions_received();
  s.link = link_.received();
  return s;
}

void VehicleEndpoint::Status(uint8_t severity, const std::string& text) {
  StatusText m;
  m.severity = severity;
  m.SetText(text);
  link_.Send(m);
}

void VehicleEndpoint::Run(const std::atomic<bool>& stop, double duration_s) {
  const double end = link_.Now() + duration_s;
  const double step = 1.0 / options_.step_rate_hz;
  Frame frame;
  while (!stop.load() && link_.Now() < end) {
    const double wait = std::clamp(last_step_s_ + step - link_.Now(), 0.0, kMaxPollS);
    if (link_.Poll(&frame, wait)) {
      Handle(frame, link_.Now());
      continue;  // drain what is queued before stepping
    }
    Periodic(link_.Now());
  }
}

void VehicleEndpoint::Service() {
  Frame frame;
  while (link_.Poll(&frame, 0)) Handle(frame, link_.Now());
  Periodic(link_.Now());
}

// ---- received frames ---------------------------------------------------------------

void VehicleEndpoint::Handle(const Frame& frame, double now_s) {
  if (auto m = Decode<SetPositionTargetLocalNed>(frame)) {
    HandlePositionTarget(*m, now_s);
  } else if (auto a = Decode<SetAttitudeTarget>(frame)) {
    HandleAttitudeTarget(*a, now_s);
  } else if (auto c = Decode<CommandLong>(frame)) {
    if (c->target_system == options_.system_id) HandleCommand(*c, frame);
  } else if (auto t = Decode<Timesync>(frame)) {
    HandleTimesync(*t, frame, now_s);
  } else {
    missions_.Handle(frame, now_s);
  }
}

void VehicleEndpoint::HandlePositionTarget(const SetPositionTargetLocalNed& m, double now_s) {
  const Mode mode = backend_.State().mode;
  if (m.target_system != options_.system_id || !AcceptsSetpoints(mode)) return;
  if (RefusedNonFinite(NonFiniteField(m))) return;
  ApplyPositionTarget(m, &setpoint_);
  setpoint_.t_s = 1e-3 * m.time_boot_ms;
  setpoint_.mode = mode;  // wheel, transition, air or landing
  FollowSetpoint(now_s);
  PositionTargetLocalNed echo;
  echo.time_boot_ms = m.time_boot_ms;
  static_cast<PositionTargetFields&>(echo) = m;
  link_.Send(echo);
}

void VehicleEndpoint::HandleAttitudeTarget(const SetAttitudeTarget& m, double now_s) {
  if (m.target_system != options_.system_id || !AcceptsSetpoints(backend_.State().mode)) return;
  if (RefusedNonFinite(NonFiniteField(m))) return;
  ApplyAttitudeTarget(m, options_.max_total_thrust_n, &setpoint_);
  setpoint_.t_s = 1e-3 * m.time_boot_ms;
  FollowSetpoint(now_s);
  AttitudeTarget echo;
  echo.time_boot_ms = m.time_boot_ms;
  static_cast<AttitudeTargetFields&>(echo) = m;
  link_.Send(echo);
}

// A setpoint message with a field that is not finite is refused whole, with a
// STATUSTEXT naming the field: neither echoed nor followed, so that the state the
// backend integrates stays finite.
bool VehicleEndpoint::RefusedNonFinite(const std::string& field) {
  if (field.empty()) return false;
  ++stats_.setpoints_refused;
  Status(mav::kSeverityWarning, "setpoint refused: " + field + " not finite");
  return true;
}

// A setpoint message was accepted: followed once a mode command engaged the stream.
void VehicleEndpoint::FollowSetpoint(double now_s) {
  ++stats_.setpoints;
  if (control_ != Control::kEngaged && control_ != Control::kStreaming) return;
  backend_.Track(setpoint_);
  last_setpoint_s_ = now_s;
  control_ = Control::kStreaming;
}

void VehicleEndpoint::HandleTimesync(const Timesync& t, const Frame& frame, double now_s) {
  if (t.tc1 != 0) return;  // an answer, not a request
  Timesync reply;
  reply.tc1 = static_cast<int64_t>((now_s - boot_s_) * 1e9);
  reply.ts1 = t.ts1;
  reply.target_system = frame.system_id;
  reply.target_component = frame.component_id;
  link_.Send(reply);
}

void VehicleEndpoint::HandleCommand(const CommandLong& c, const Frame& frame) {
  ++stats_.commands;
  CommandAck ack;
  ack.command = c.command;
  ack.target_system = frame.system_id;
  ack.target_component = frame.component_id;
  if (c.command == mav::kCmdMissionStart) {
    ack.result = StartMission();
  } else if (c.command == mav::kCmdDoSetMode) {
    ack.result = SetMode(c);
  } else {
    ack.result = mav::kResultUnsupported;
  }
  link_.Send(ack);
}

uint8_t VehicleEndpoint::StartMission() {
  if (missions_.mission().empty() || missions_.receiving()) return mav::kResultDenied;
  // A retransmitted start does not restart the mission.
  if (control_ == Control::kPlaying || control_ == Control::kBackendFlies) return mav::kResultAccepted;
  MissionDecode decoded = DecodeMission(missions_.mission());
  if (decoded.status != MissionDecodeStatus::kOk || decoded.sequence.items.empty()) {
    Status(mav::kSeverityError, "mission start refused: " + decoded.message);
    return mav::kResultDenied;
  }
  const double offset = Distance(backend_.State().p_WA, decoded.sequence.items[0].p_WA);
  if (offset > options_.max_start_offset_m) {
    std::ostringstream why;  // STATUSTEXT holds 50 characters
    why << std::fixed << std::setprecision(2) << "start refused: " << offset << " m from setpoint 0 (max "
        << options_.max_start_offset_m << ")";
    Status(mav::kSeverityError, why.str());
    return mav::kResultDenied;
  }
  if (backend_.FlySequence(decoded.sequence)) {
    control_ = Control::kBackendFlies;
  } else {
    player_.emplace(std::move(decoded.sequence), commanded_);
    control_ = Control::kPlaying;
  }
  return mav::kResultAccepted;
}

uint8_t VehicleEndpoint::SetMode(const CommandLong& c) {
  player_.reset();
  if (control_ == Control::kPlaying || control_ == Control::kBackendFlies) control_ = Control::kIdle;
  const auto custom = static_cast<uint32_t>(c.param2);
  const bool flag = (static_cast<uint32_t>(c.param1) & mav::kModeFlagCustomModeEnabled) != 0;
  const std::optional<Mode> wanted = ModeFromCustomMode(custom);
  if (!flag || !wanted || static_cast<float>(custom) != c.param2) return mav::kResultDenied;
  if (commanded_ == *wanted && backend_.State().mode == commanded_) {
    // Already there (or a retransmitted command).
    if (control_ == Control::kIdle) control_ = Control::kEngaged;
    return mav::kResultAccepted;
  }
  // Given to the backend even when its state shows the mode already (a simulator may
  // get there by itself): the backend then takes the new mode's setpoints.
  if (!backend_.SetMode(*wanted)) return mav::kResultTemporarilyRejected;
  commanded_ = *wanted;
  control_ = Control::kEngaged;
  Status(mav::kSeverityInfo, std::string("mode ") + VehicleModeName(*wanted));
  return mav::kResultAccepted;
}

// ---- the periodic part ---------------------------------------------------------------

void VehicleEndpoint::Periodic(double now_s) {
  StepBackend(now_s);
  const VehicleState st = backend_.State();
  SendHeartbeat(now_s, st);
  SendTelemetry(now_s, st);
  CheckSetpointTimeout(now_s, st);
  missions_.Periodic(now_s);
}

void VehicleEndpoint::StepBackend(double now_s) {
  // Backend steps at a fixed rate, catching up at most kMaxCatchUpS after a stall (a
  // busy machine), so that the vehicle keeps pace with the ground's clock. An uploaded
  // sequence is played on the steps' clock, so that a late call replays the timeline
  // as it would have run.
  const double step = 1.0 / options_.step_rate_hz;
  if (now_s - last_step_s_ > kMaxCatchUpS) last_step_s_ = now_s - kMaxCatchUpS;
  while (last_step_s_ + step <= now_s) {
    last_step_s_ += step;
    if (control_ == Control::kPlaying) PlayStep(step);
    if (control_ == Control::kBackendFlies) WatchBackendFlight();
    backend_.Step(step);
  }
}

void VehicleEndpoint::PlayStep(double step_s) {
  const PlayStatus status = player_->Step(step_s, backend_);
  commanded_ = player_->commanded();
  if (status == PlayStatus::kPlaying) return;
  if (status == PlayStatus::kFlown) {
    ++stats_.missions_flown;
    Status(mav::kSeverityInfo, "mission flown: holding");
  } else {
    Status(mav::kSeverityError, player_->message());
  }
  player_.reset();
  control_ = Control::kIdle;
}

void VehicleEndpoint::WatchBackendFlight() {
  const SequenceFlight f = backend_.SequenceProgress();
  if (f.status == SequenceStatus::kFlying) return;
  control_ = Control::kIdle;
  commanded_ = backend_.State().mode;
  if (f.status == SequenceStatus::kFlown) {
    ++stats_.missions_flown;
    Status(mav::kSeverityInfo, "mission flown: holding");
  } else {
    Status(mav::kSeverityError, "mission: " + (f.message.empty() ? std::string("ended") : f.message));
  }
}

void VehicleEndpoint::SendHeartbeat(double now_s, const VehicleState& st) {
  // A change of mode is announced at once (the ground times mode switches by it).
  if (now_s < next_heartbeat_s_ && st.mode == announced_mode_) return;
  announced_mode_ = st.mode;
  next_heartbeat_s_ = now_s + 1.0 / options_.bridge.heartbeat_rate_hz;
  Heartbeat hb;
  hb.type = mav::kTypeGeneric;
  hb.autopilot = mav::kAutopilotGeneric;
  hb.base_mode = mav::kModeFlagCustomModeEnabled | mav::kModeFlagGuidedEnabled;
  hb.custom_mode = CustomModeOf(st.mode);
  hb.system_status = mav::kStateActive;
  link_.Send(hb);
  SystemTime t;
  t.time_boot_ms = static_cast<uint32_t>((now_s - boot_s_) * 1000);
  t.time_unix_usec = static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                               std::chrono::system_clock::now().time_since_epoch())
                                               .count());
  link_.Send(t);
}

void VehicleEndpoint::SendTelemetry(double now_s, const VehicleState& st) {
  if (now_s < next_telemetry_s_) return;
  next_telemetry_s_ = std::max(next_telemetry_s_ + 1.0 / options_.bridge.telemetry_rate_hz, now_s - 0.1);
  const auto boot_ms = static_cast<uint32_t>((now_s - boot_s_) * 1000);
  link_.Send(AttitudeOf(st, boot_ms));
  link_.Send(LocalPositionOf(st, boot_ms));
}

void VehicleEndpoint::CheckSetpointTimeout(double now_s, const VehicleState& st) {
  // Setpoints stopped: hold on the ground, land in the air.
  if (control_ != Control::kStreaming || now_s - last_setpoint_s_ <= options_.bridge.setpoint_timeout_s) return;
  control_ = Control::kIdle;
  const bool air = st.mode == Mode::kAir;
  commanded_ = air ? Mode::kLanding : Mode::kHold;
  backend_.SetMode(commanded_);
  // A stream whose last setpoint stood on the ground at rest has ended as commanded: the
  // hold keeps the vehicle where it was told to stop. Stopped in the air or while
  // moving (the link lost, the ground interrupted) is a failsafe. A ground setpoint's
  // speed is its forward speed (the body-frame message; its local one carries no
  // velocity, so v_W may still hold the air's).
  const bool ground_setpoint = setpoint_.mode == Mode::kWheel || setpoint_.mode == Mode::kTransition;
  const bool ended_at_rest = !air && ground_setpoint && std::abs(setpoint_.forward_speed_mps) <= kAtRestMps;
  if (ended_at_rest) {
    Status(mav::kSeverityInfo, "setpoints ended at rest: holding");
    return;
  }
  ++stats_.failsafes;
  Status(mav::kSeverityWarning, air ? "setpoints stopped: landing" : "setpoints stopped: holding");
}

}  // namespace capsule::firmware_bridge
