// libFuzzer entry point for the ULog parser: any input must give a Ulog or a UlogError,
// never a crash, a leak or undefined behaviour (built with ASan and UBSan), and every
// byte must be accounted for. Both recovery modes are exercised.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "capsule/sysid/ulog.h"

namespace {

void Check(const std::uint8_t* data, std::size_t size, bool resync) {
  capsule::sysid::UlogReadOptions options;
  options.resync_on_corruption = resync;
  try {
    const capsule::sysid::Ulog log = capsule::sysid::ParseUlog(data, size, "fuzz", options);
    const auto& s = log.stats();
    if (16 + s.parsed_bytes + s.dropped_bytes + s.skipped_bytes != size) std::abort();
    for (const auto& t : log.topics()) {
      for (const auto& f : t.fields()) (void)t.Value(t.count() - 1, f);
    }
    for (const auto& i : log.info()) (void)i.ToString();
    for (const auto& m : log.multi_info()) (void)m.Joined();
  } catch (const capsule::sysid::UlogError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Check(data, size, true);
  Check(data, size, false);
  return 0;
}
