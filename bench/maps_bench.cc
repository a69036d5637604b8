// maps_bench: load, ground model and distance field times and peak memory on `hills`
// maps of 50, 100 and 200 m square at 0.1 m (or the sizes given as arguments).
// Each size runs in its own child process, so that the peak resident memory reported
// (getrusage of the child) is that map's alone. The map is generated and written to a
// temporary .bt by another child first (not timed). Single-threaded throughout.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/map_file.h"
#include "capsule/maps/scenarios.h"

namespace {

// CPU time of this process: the machine may be shared, and every step is single-threaded.
struct Clock {
  using time_point = double;
  static double now() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
  }
};
double Since(double t0) { return Clock::now() - t0; }

struct Row {
  double load_s, ground_s, edt_s;
  long long voxels, surfaces;
  double file_mb;
};

// Runs `job` in a child; returns its peak RSS [MiB] and fills `row` through a pipe.
template <class Job>
double InChild(Job&& job, Row* row) {
  int fd[2];
  if (pipe(fd) != 0) std::exit(1);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Row r = job();
    if (write(fd[1], &r, sizeof r) != static_cast<ssize_t>(sizeof r)) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  Row r{};
  const ssize_t got = read(fd[0], &r, sizeof r);
  close(fd[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  if (got != static_cast<ssize_t>(sizeof r) || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "child failed\n");
    std::exit(1);
  }
  if (row) *row = r;
  return usage.ru_maxrss / 1024.0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes{50, 100, 200};
  if (argc > 1) {
    sizes.clear();
    for (int a = 1; a < argc; ++a) sizes.push_back(std::atof(argv[a]));
  }
  const double r = 0.1;
  std::printf("maps_bench: hills at %.2f m, one core; CPU times in s, peak resident memory in MiB\n", r);
  std::printf("| size m | columns | voxels | file MB | load s | ground s | distance s | peak MiB |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (double size : sizes) {
    const std::string path = "/tmp/maps_bench_hills_" + std::to_string(static_cast<int>(size)) + "_" +
                             std::to_string(getpid()) + ".bt";
    Row row{};
    InChild([&] {
      capsule::maps::ScenarioOptions o;
      o.resolution_m = r;
      o.size_m = size;
      capsule::maps::WriteMapBt(capsule::maps::MakeScenario("hills", o), path);
      return Row{};
    }, nullptr);
    const double peak = InChild([&] {
      Row out{};
      auto t0 = Clock::now();
      const capsule::maps::LoadedMap map = capsule::maps::LoadMap(path);
      out.load_s = Since(t0);
      t0 = Clock::now();
      const capsule::maps::GroundModel ground(map.grid, capsule::maps::GroundRules{});
      out.ground_s = Since(t0);
      t0 = Clock::now();
      const capsule::maps::DistanceField field(map.grid, capsule::maps::UnknownPolicy::kObstacle);
      out.edt_s = Since(t0);
      out.voxels = static_cast<long long>(map.grid.voxel_count());
      out.surfaces = static_cast<long long>(ground.surface_count());
      FILE* f = std::fopen(path.c_str(), "rb");
      std::fseek(f, 0, SEEK_END);
      out.file_mb = std::ftell(f) / 1e6;
      std::fclose(f);
      return out;
    }, &row);
    std::remove(path.c_str());
    std::printf("| %.0f | %lld | %lld | %.1f | %.2f | %.2f | %.2f | %.0f |\n", size, row.surfaces, row.voxels,
                row.file_mb, row.load_s, row.ground_s, row.edt_s, peak);
    std::fflush(stdout);
  }
  return 0;
}
