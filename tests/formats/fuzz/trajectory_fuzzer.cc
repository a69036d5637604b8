// libFuzzer entry point of the trajectory.json reader: any bytes give a trajectory or a
// TrajectoryFileError (capsule::InputError), never a crash, a hang or a sanitizer
// report. A trajectory that reads is written back and read again to the same text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "capsule/formats/trajectory.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const capsule::formats::Trajectory t = capsule::formats::TrajectoryFromJsonText(text, "fuzz");
    const std::string written = capsule::formats::TrajectoryToJsonText(t);
    const std::string again =
        capsule::formats::TrajectoryToJsonText(capsule::formats::TrajectoryFromJsonText(written, "fuzz"));
    if (again != written) std::abort();  // a trajectory must survive its own round trip
  } catch (const capsule::formats::TrajectoryFileError&) {
  }
  return 0;
}
