// Reading a file a test wrote and editing the text of a test's input (tests only).
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace capsule::test_support {

// The bytes of the file at `path` ("" when it cannot be opened).
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `text` with its first `from` replaced by `to`; throws std::out_of_range when `from`
// does not occur (a test whose edit misses its target fails).
inline std::string ReplacedOnce(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

}  // namespace capsule::test_support
