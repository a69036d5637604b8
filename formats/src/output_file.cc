#include "capsule/formats/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

namespace capsule::formats {
namespace {

constexpr std::size_t kBufferBytes = 1 << 16;

std::string Reason() { return std::strerror(errno); }

// The folder and the file name of `path` ("." for a bare name).
std::pair<std::string, std::string> Split(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return {".", path};
  return {slash == 0 ? "/" : path.substr(0, slash), path.substr(slash + 1)};
}

mode_t NewFileMode() {
  const mode_t mask = umask(0);
  umask(mask);
  return 0666 & ~mask;
}

}  // namespace

OutputFile::OutputFile(const std::string& path, const std::string& suffix) : path_(path) {
  const auto [dir, name] = Split(path);
  if (name.empty()) throw OutputError("cannot write '" + path + "': the name is a folder");
  const std::string pattern = (dir == "/" ? "" : dir) + "/." + name + ".XXXXXX" + suffix;
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  fd_ = mkstemps(buf.data(), static_cast<int>(suffix.size()));
  if (fd_ < 0) throw OutputError("cannot write '" + path + "': cannot create a file in '" + dir + "': " + Reason());
  temp_path_ = buf.data();
  struct stat old {};
  const mode_t mode = stat(path.c_str(), &old) == 0 ? (old.st_mode & 07777) : NewFileMode();
  if (fchmod(fd_, mode) != 0) Fail("cannot set its permissions");
  buffer_.reserve(kBufferBytes);
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) close(fd_);
  if (!committed_ && !temp_path_.empty()) unlink(temp_path_.c_str());
}

void OutputFile::Fail(const std::string& what) const {
  throw OutputError("writing '" + path_ + "' failed: " + what + ": " + Reason() + " (the old file, if any, is unchanged)");
}

void OutputFile::Write(std::string_view bytes) {
  if (fd_ < 0) throw OutputError("writing '" + path_ + "' after it was committed");
  if (buffer_.size() + bytes.size() > kBufferBytes) Flush();
  if (bytes.size() >= kBufferBytes) {
    buffer_.assign(bytes);
    Flush();
  } else {
    buffer_.append(bytes);
  }
}

void OutputFile::Flush() {
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      Fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void OutputFile::Commit() {
  if (fd_ < 0) throw OutputError("writing '" + path_ + "': committed twice");
  Flush();
  if (fsync(fd_) != 0) Fail("fsync");
  const int fd = fd_;
  fd_ = -1;
  if (close(fd) != 0) Fail("close");
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) Fail("rename");
  committed_ = true;
  // The rename is on disk once the folder is; a folder that cannot be opened or synced
  // (some file systems refuse) leaves the new file in place all the same.
  const int dir = open(Split(path_).first.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    fsync(dir);
    close(dir);
  }
}

void WriteFileAtomically(const std::string& path, std::string_view bytes) {
  OutputFile out(path);
  out.Write(bytes);
  out.Commit();
}

bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  if (a.empty() || b.empty() || stat(a.c_str(), &sa) != 0 || stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

}  // namespace capsule::formats
