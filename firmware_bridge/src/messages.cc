#include "capsule/firmware_bridge/messages.h"

#include <algorithm>

namespace capsule::firmware_bridge {

void StatusText::SetText(const std::string& t) {
  text.fill(0);
  std::copy_n(t.begin(), std::min(t.size(), text.size()), text.begin());
}

std::string StatusText::Text() const {
  size_t n = 0;
  while (n < text.size() && text[n] != 0) ++n;
  return std::string(text.data(), n);
}

const std::vector<const MessageInfo*>& KnownMessages() {
  static const std::vector<const MessageInfo*> known = [] {
    std::vector<const MessageInfo*> v = {
        &InfoOf<Heartbeat>(), &InfoOf<SystemTime>(), &InfoOf<Attitude>(),
        &InfoOf<LocalPositionNed>(), &InfoOf<MissionRequestList>(), &InfoOf<MissionCount>(),
        &InfoOf<MissionClearAll>(), &InfoOf<MissionAck>(), &InfoOf<MissionRequestInt>(),
        &InfoOf<MissionItemInt>(), &InfoOf<CommandLong>(), &InfoOf<CommandAck>(),
        &InfoOf<SetAttitudeTarget>(), &InfoOf<AttitudeTarget>(),
        &InfoOf<SetPositionTargetLocalNed>(), &InfoOf<PositionTargetLocalNed>(),
        &InfoOf<Timesync>(), &InfoOf<StatusText>()};
    std::sort(v.begin(), v.end(), [](auto* a, auto* b) { return a->id < b->id; });
    return v;
  }();
  return known;
}

const MessageInfo* FindMessageInfo(uint32_t id) {
  // Direct table for the ids capsule knows (all below 256).
  static const std::array<const MessageInfo*, 256> table = [] {
    std::array<const MessageInfo*, 256> t{};
    for (const MessageInfo* m : KnownMessages()) t[m->id] = m;
    return t;
  }();
  return id < table.size() ? table[id] : nullptr;
}

}  // namespace capsule::firmware_bridge
