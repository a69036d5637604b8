#include "capsule/formats/mode.h"

#include "capsule/formats/enum_names.h"

namespace capsule::formats {
namespace {

constexpr EnumNames<Mode, 6> kModeNames{{{Mode::kWheel, "wheel"}, {Mode::kTransition, "transition"},
                                         {Mode::kTakeoff, "takeoff"}, {Mode::kAir, "air"},
                                         {Mode::kLanding, "landing"}, {Mode::kHold, "hold"}}};

}  // namespace

const char* ToString(Mode mode) { return NameOf(kModeNames, mode, "unknown"); }

std::optional<Mode> ModeFromString(std::string_view name) { return ValueOf(kModeNames, name); }

bool SegmentModeMayFollow(Mode previous, Mode next) {
  switch (previous) {
    case Mode::kWheel: return next == Mode::kWheel || next == Mode::kTakeoff;
    case Mode::kTakeoff: return next == Mode::kAir || next == Mode::kLanding;
    case Mode::kAir: return next == Mode::kAir || next == Mode::kLanding;
    case Mode::kLanding: return next == Mode::kWheel || next == Mode::kTakeoff;
    case Mode::kTransition:
    case Mode::kHold: return false;
  }
  return false;
}

}  // namespace capsule::formats
