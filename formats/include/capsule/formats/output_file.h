// Atomic outputs: every file a command writes (plan.json, trajectory.json, maps, robot
// files, CSV logs, PNG pictures, reports) goes through OutputFile, so a failed run
// leaves the old file as it was and no reader ever sees half a file.
//
// The bytes go to a temporary file in the target's own folder (a rename is atomic only
// within one file system), every write(2) is checked, then the file is fsync'ed, closed
// and renamed over the target, and the folder is fsync'ed so the rename itself is on
// disk. Until Commit() the target is untouched; an OutputFile destroyed without Commit()
// removes its temporary file. A failure (full disk, file-size limit, no permission)
// throws OutputError naming the target and the system's reason.
//
// It lives in formats because formats is the lowest module that every writer links:
// maps (map files, rendered maps), planner (plan pictures), control (the simulator's
// CSV log), logs, report (gnuplot figures), mission and apps all know it, and it knows
// none of them.
//
// The same file also holds the identity check that keeps an output off the run's inputs:
// SameFile compares (st_dev, st_ino), so another name, a symlink or a hard link for an
// input is caught as well.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace capsule::formats {

// A file that could not be written. Not bad input: the run failed (exit code 1).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class OutputFile {
 public:
  // Creates the temporary file beside `path` (".NAME.XXXXXX" in path's folder, with
  // `suffix` at the end for programs that read the file type from its name). A file
  // that replaces an existing one keeps that file's permissions; a new file gets 0666
  // less the umask, as open(2) would give it.
  explicit OutputFile(const std::string& path, const std::string& suffix = "");
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Appends `bytes` (buffered; full buffers go out with checked write(2) calls).
  void Write(std::string_view bytes);
  // Flushes, fsyncs, closes and renames the temporary file over the target.
  void Commit();

  const std::string& path() const { return path_; }
  // The temporary file, for a program that writes the file itself (gnuplot); Commit()
  // then renames what that program wrote.
  const std::string& temp_path() const { return temp_path_; }

 private:
  void Flush();
  [[noreturn]] void Fail(const std::string& what) const;

  std::string path_;
  std::string temp_path_;
  std::string buffer_;
  int fd_ = -1;
  bool committed_ = false;
};

// Writes `bytes` to `path` through an OutputFile.
void WriteFileAtomically(const std::string& path, std::string_view bytes);

// True when both paths name one existing file (same st_dev and st_ino).
bool SameFile(const std::string& a, const std::string& b);

}  // namespace capsule::formats
