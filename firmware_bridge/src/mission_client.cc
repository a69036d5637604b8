#include "capsule/firmware_bridge/mission_client.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "capsule/firmware_bridge/setpoint_messages.h"
#include "capsule/formats/enum_names.h"

namespace capsule::firmware_bridge {

MissionOptions MissionOptionsFrom(const robot::Robot& robot) {
  MissionOptions o;
  o.timeout_s = robot.bridge.mission_timeout_s;
  return o;
}

constexpr formats::EnumNames<MissionStatus, 7> kMissionStatusNames{{
    {MissionStatus::kVerified, "verified"}, {MissionStatus::kUploaded, "uploaded"},
    {MissionStatus::kDownloaded, "downloaded"}, {MissionStatus::kStarted, "started"},
    {MissionStatus::kRejected, "rejected by the vehicle"}, {MissionStatus::kTimedOut, "timed out"},
    {MissionStatus::kMismatch, "read back differs"}}};

const char* ToString(MissionStatus status) { return formats::NameOf(kMissionStatusNames, status, "unknown"); }

std::string MissionResult::Summary() const {
  std::ostringstream s;
  s << ToString(status) << ": " << items << " items, " << retransmissions
    << " retransmissions, " << std::fixed << std::setprecision(3) << duration_s << " s";
  if (status == MissionStatus::kMismatch) {
    s << ", " << mismatches << " items differ (first: " << first_mismatch << ")";
  }
  if (status == MissionStatus::kRejected) s << ", result " << int(vehicle_result);
  if (status == MissionStatus::kRejected && !vehicle_text.empty()) s << ", vehicle says \"" << vehicle_text << "\"";
  return s.str();
}

MissionResult UploadMission(Link& link, const std::vector<MissionItemInt>& items,
                            const MissionOptions& o) {
  MissionResult r;
  r.items = items.size();
  const double start = link.Now();
  const uint16_t n = static_cast<uint16_t>(items.size());
  MissionCount count;
  count.target_system = o.target_system;
  count.target_component = o.target_component;
  count.count = n;
  auto send_item = [&](uint16_t seq) {
    MissionItemInt it = items[seq];
    it.target_system = o.target_system;
    it.target_component = o.target_component;
    link.Send(it);
  };
  link.Send(count);
  int last_sent = -1;  // -1: the count
  int highest_requested = -1;
  double last_progress = link.Now();
  int retries = 0;
  Frame f;
  while (true) {
    const double left = last_progress + o.timeout_s - link.Now();
    if (left > 0 && link.Poll(&f, left)) {
      if (f.system_id != o.target_system) continue;
      if (auto req = Decode<MissionRequestInt>(f)) {
        if (req->seq >= n) continue;
        send_item(req->seq);
        last_sent = req->seq;
        if (req->seq > highest_requested) {
          highest_requested = req->seq;
          retries = 0;
          last_progress = link.Now();
        }
      } else if (auto ack = Decode<MissionAck>(f)) {
        if (ack->type != mav::kMissionAccepted) {
          r.status = MissionStatus::kRejected;
          r.vehicle_result = ack->type;
          break;
        }
        if (n == 0 || highest_requested == n - 1) {
          r.status = MissionStatus::kUploaded;
          break;
        }
      }
      continue;
    }
    if (++retries > o.retries) {
      r.status = MissionStatus::kTimedOut;
      break;
    }
    ++r.retransmissions;
    if (last_sent < 0) {
      link.Send(count);
    } else {
      send_item(static_cast<uint16_t>(last_sent));
    }
    last_progress = link.Now();
  }
  r.duration_s = link.Now() - start;
  return r;
}

MissionResult DownloadMission(Link& link, const MissionOptions& o,
                              std::vector<MissionItemInt>* items) {
  MissionResult r;
  const double start = link.Now();
  items->clear();
  Frame f;
  // Ask for the count until it comes.
  MissionRequestList list;
  list.target_system = o.target_system;
  list.target_component = o.target_component;
  int count = -1;
  for (int attempt = 0; attempt <= o.retries && count < 0; ++attempt) {
    if (attempt > 0) ++r.retransmissions;
    link.Send(list);
    const double deadline = link.Now() + o.timeout_s;
    while (count < 0) {
      const double left = deadline - link.Now();
      if (left <= 0 || !link.Poll(&f, left)) break;
      if (f.system_id != o.target_system) continue;
      if (auto c = Decode<MissionCount>(f)) count = c->count;
    }
  }
  if (count < 0) {
    r.duration_s = link.Now() - start;
    return r;
  }
  r.items = static_cast<size_t>(count);
  items->reserve(r.items);
  for (uint16_t seq = 0; seq < count; ++seq) {
    MissionRequestInt req;
    req.target_system = o.target_system;
    req.target_component = o.target_component;
    req.seq = seq;
    bool got = false;
    for (int attempt = 0; attempt <= o.retries && !got; ++attempt) {
      if (attempt > 0) ++r.retransmissions;
      link.Send(req);
      const double deadline = link.Now() + o.timeout_s;
      while (!got) {
        const double left = deadline - link.Now();
        if (left <= 0 || !link.Poll(&f, left)) break;
        if (f.system_id != o.target_system) continue;
        if (auto it = Decode<MissionItemInt>(f); it && it->seq == seq) {
          items->push_back(*it);
          got = true;
        }
      }
    }
    if (!got) {
      r.duration_s = link.Now() - start;
      return r;
    }
  }
  MissionAck ack;
  ack.target_system = o.target_system;
  ack.target_component = o.target_component;
  link.Send(ack);
  r.status = MissionStatus::kDownloaded;
  r.duration_s = link.Now() - start;
  return r;
}

MissionResult StartMission(Link& link, const MissionOptions& o) {
  MissionResult r;
  const double start = link.Now();
  CommandLong c;
  c.target_system = o.target_system;
  c.target_component = o.target_component;
  c.command = mav::kCmdMissionStart;
  Frame f;
  for (int attempt = 0; attempt <= o.retries; ++attempt) {
    if (attempt > 0) ++r.retransmissions;
    c.confirmation = static_cast<uint8_t>(std::min(attempt, 255));
    link.Send(c);
    const double deadline = link.Now() + o.timeout_s;
    while (true) {
      const double left = deadline - link.Now();
      if (left <= 0 || !link.Poll(&f, left)) break;
      if (f.system_id != o.target_system) continue;
      if (auto text = Decode<StatusText>(f); text && text->severity <= mav::kSeverityError) {
        r.vehicle_text = text->Text();
      }
      if (auto ack = Decode<CommandAck>(f); ack && ack->command == mav::kCmdMissionStart) {
        r.status = ack->result == mav::kResultAccepted ? MissionStatus::kStarted : MissionStatus::kRejected;
        r.vehicle_result = ack->result;
        r.duration_s = link.Now() - start;
        return r;
      }
    }
  }
  r.duration_s = link.Now() - start;
  return r;
}

MissionResult UploadAndVerify(Link& link, const std::vector<MissionItemInt>& items,
                              const MissionOptions& options) {
  MissionResult up = UploadMission(link, items, options);
  if (up.status != MissionStatus::kUploaded) return up;
  std::vector<MissionItemInt> back;
  MissionResult down = DownloadMission(link, options, &back);
  MissionResult r;
  r.items = items.size();
  r.retransmissions = up.retransmissions + down.retransmissions;
  r.duration_s = up.duration_s + down.duration_s;
  if (down.status != MissionStatus::kDownloaded) {
    r.status = down.status;
    return r;
  }
  if (back.size() != items.size()) {
    r.status = MissionStatus::kMismatch;
    r.mismatches = back.size() > items.size() ? back.size() - items.size() : items.size() - back.size();
    r.first_mismatch = std::min(back.size(), items.size());
    return r;
  }
  for (size_t i = 0; i < items.size(); ++i) {
    if (!SameMissionItem(items[i], back[i])) {
      if (r.mismatches++ == 0) r.first_mismatch = i;
    }
  }
  r.status = r.mismatches == 0 ? MissionStatus::kVerified : MissionStatus::kMismatch;
  return r;
}

}  // namespace capsule::firmware_bridge
