// libFuzzer entry point: any bytes given to the map loader must give a map or a
// MapFileError, never a crash, a hang or a sanitizer report.
#include <cstddef>
#include <cstdint>
#include <string>

#include "capsule/maps/map_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const capsule::maps::LoadedMap map =
        capsule::maps::LoadMapFromBytes(std::string(reinterpret_cast<const char*>(data), size), "fuzz",
                                         std::size_t{64} << 20);  // 64 Mi voxels: stay in libFuzzer's memory limit
    (void)map;
  } catch (const capsule::maps::MapFileError&) {
  }
  return 0;
}
