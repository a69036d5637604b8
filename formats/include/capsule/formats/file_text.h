// Reading a whole input file into memory with a size cap: at most the cap (and one
// chunk) is ever held, also for a pipe or a file that grows while it is read. The one
// capped reader of every input file (plan.json, trajectory.json, the robot file).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace capsule::formats {

struct FileText {
  bool opened = false;     // false: the file could not be opened
  bool too_large = false;  // more than the cap: `text` is incomplete, not to be parsed
  std::string text;        // the file's bytes
  std::uintmax_t bytes = 0;  // the file's size (too_large on a pipe: the bytes read)
};

FileText ReadFileText(const std::string& path, std::size_t max_bytes);

// "<bytes> bytes, larger than <kind> can be (<max_bytes> bytes)".
std::string TooLargeText(std::uintmax_t bytes, std::size_t max_bytes, const std::string& kind);

}  // namespace capsule::formats
