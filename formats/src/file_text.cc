#include "capsule/formats/file_text.h"

#include <filesystem>
#include <fstream>

namespace capsule::formats {

FileText ReadFileText(const std::string& path, std::size_t max_bytes) {
  FileText f;
  std::ifstream in(path, std::ios::binary);
  if (!in) return f;
  f.opened = true;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    f.text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (f.text.size() > max_bytes) {
      f.too_large = true;
      break;
    }
  }
  f.bytes = f.text.size();
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (f.too_large && !ec && size > f.bytes) f.bytes = size;
  return f;
}

std::string TooLargeText(std::uintmax_t bytes, std::size_t max_bytes, const std::string& kind) {
  return std::to_string(bytes) + " bytes, larger than " + kind + " can be (" + std::to_string(max_bytes) + " bytes)";
}

}  // namespace capsule::formats
