// maps_bench: load, ground model and distance field times and peak memory on `hills`
// maps of 50, 100 and 200 m square at 0.1 m (or the sizes given as arguments), and the
// conditioning stage's time and peak memory on the largest of them as a simulated lidar
// sweep maps it (no floor, a blind band, holes: conditioning.h).
// Each size runs in its own child process, so that the peak resident memory reported
// (getrusage of the child) is that map's alone. The map is generated and written to a
// temporary .bt by another child first (not timed). Single-threaded throughout.
// Usage: maps_bench [--quick] [--summary FILE] [size_m ...]
//   --quick: 50 and 100 m only; --summary FILE appends, per size, the ground-model and
//   distance-field times and the peak memory as area<TAB>quantity<TAB>value<TAB>unit<TAB>
//   target rows for bench/run's combined table (targets: the issue's, for 200 m).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "capsule/maps/conditioning.h"
#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/ground_rules.h"
#include "capsule/maps/map_file.h"
#include "capsule/maps/scenarios.h"
#include "capsule/maps/sensor_scan.h"
#include "capsule/robot/robot_file.h"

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

// Size of a written map file, in MB; the bench stops if it is not there.
double FileMegabytes(const std::string& path) {
  std::error_code error;
  const std::uintmax_t bytes = std::filesystem::file_size(path, error);
  if (error) {
    std::fprintf(stderr, "maps_bench: cannot read the size of %s: %s\n", path.c_str(), error.message().c_str());
    std::exit(1);
  }
  return static_cast<double>(bytes) / 1e6;
}

struct Row {
  double load_s, ground_s, edt_s;
  double scan_s, condition_s;  // the sweep table only
  long long poses, floor_columns;
  long long voxels, surfaces;
  double file_mb;
  double max_diff_m;  // dynamicEDT3D comparison only
  long long compared;
};

// dynamicEDT3D (OctoMap's companion EDT) on the same file, clamped at the same
// distance as ours; returns its update time and the largest difference from our field
// over a sample of free voxel centres below the clamp.
Row RunDynamicEdt(const std::string& path) {
  Row out{};
  octomap::OcTree tree(0.1);
  tree.readBinary(path);
  double x0, y0, z0, x1, y1, z1;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  const capsule::maps::LoadedMap map = capsule::maps::LoadMap(path);
  const capsule::maps::DistanceField ours(map.grid, capsule::maps::UnknownPolicy::kObstacle);
  const float max_dist = 5.0f;
  auto t0 = Clock::now();
  DynamicEDTOctomap edt(max_dist, &tree, octomap::point3d(x0, y0, z0), octomap::point3d(x1, y1, z1), true);
  edt.update();
  out.edt_s = Since(t0);
  std::mt19937 rng(1);
  for (int n = 0; n < 20000; ++n) {
    const int i = static_cast<int>(rng() % map.grid.nx()), j = static_cast<int>(rng() % map.grid.ny());
    const int k = static_cast<int>(rng() % map.grid.nz());
    if (map.grid.at(i, j, k) != capsule::maps::Voxel::kFree) continue;
    const double d = ours.AtVoxel(i, j, k);
    if (d >= max_dist - 0.2) continue;
    // Where the nearest obstacle is our shell outside the box (dynamicEDT3D has none),
    // the two fields differ by design: compare the rest.
    const int to_shell = std::min({i + 1, map.grid.nx() - i, j + 1, map.grid.ny() - j, k + 1, map.grid.nz() - k});
    if (d >= to_shell * map.grid.resolution_m() - 1e-9) continue;
    const Eigen::Vector3d c = ours.Centre(i, j, k);
    const float theirs = edt.getDistance(octomap::point3d(c.x(), c.y(), c.z()));
    if (theirs == DynamicEDTOctomap::distanceValue_Error) continue;
    out.max_diff_m = std::max(out.max_diff_m, std::abs(d - theirs));
    ++out.compared;
  }
  out.voxels = static_cast<long long>(map.grid.voxel_count());
  return out;
}

// Runs `job` in a child; returns its peak RSS [MiB] and fills `row` through a pipe.
template <class Job>
double InChild(Job&& job, Row* row) {
  std::fflush(stdout);  // or the child's exit flushes a copy of the parent's buffer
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

// Writes the hills scenario of `size_m` at `resolution_m` to `path` (in a child, so that
// its memory does not count).
void WriteHills(double size_m, double resolution_m, const std::string& path) {
  InChild([&] {
    capsule::maps::ScenarioOptions o;
    o.resolution_m = resolution_m;
    o.size_m = size_m;
    capsule::maps::WriteMapBt(capsule::maps::MakeScenario("hills", o), path);
    return Row{};
  }, nullptr);
}

// Load, ground model and distance field of the hills of every size, each in a child for
// its peak memory; the headline rows appended to `summary_file` when given.
void ScaleTable(const std::vector<double>& sizes, double r, std::FILE* summary_file) {
  std::printf("maps_bench: hills at %.2f m, one core; CPU times in s, peak resident memory in MiB\n", r);
  std::printf("| size m | columns | voxels | file MB | load s | ground s | distance s | peak MiB |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (double size : sizes) {
    const std::string path = "/tmp/maps_bench_hills_" + std::to_string(static_cast<int>(size)) + "_" +
                             std::to_string(getpid()) + ".bt";
    Row row{};
    WriteHills(size, r, path);
    const double peak = InChild([&] {
      Row out{};
      auto t0 = Clock::now();
      const capsule::maps::LoadedMap map = capsule::maps::LoadMap(path);
      out.load_s = Since(t0);
      t0 = Clock::now();
      const capsule::maps::GroundModel ground(map.grid, capsule::maps::FromRobot(capsule::robot::LoadRobot("")));
      out.ground_s = Since(t0);
      t0 = Clock::now();
      const capsule::maps::DistanceField field(map.grid, capsule::maps::UnknownPolicy::kObstacle);
      out.edt_s = Since(t0);
      out.voxels = static_cast<long long>(map.grid.voxel_count());
      out.surfaces = static_cast<long long>(ground.surface_count());
      out.file_mb = FileMegabytes(path);
      return out;
    }, &row);
    std::remove(path.c_str());
    std::printf("| %.0f | %lld | %lld | %.1f | %.2f | %.2f | %.2f | %.0f |\n", size, row.surfaces, row.voxels,
                row.file_mb, row.load_s, row.ground_s, row.edt_s, peak);
    std::fflush(stdout);
    if (summary_file != nullptr) {
      const bool big = size >= 200;
      std::fprintf(summary_file, "maps\thills %.0f m at 0.1 m: ground model (CPU)\t%.2f\ts\t%s\n", size, row.ground_s,
                   big ? "< 10" : "-");
      std::fprintf(summary_file, "maps\thills %.0f m at 0.1 m: distance field (CPU)\t%.2f\ts\t%s\n", size, row.edt_s,
                   big ? "< 10" : "-");
      std::fprintf(summary_file, "maps\thills %.0f m at 0.1 m: peak memory\t%.0f\tMiB\t%s\n", size, peak,
                   big ? "< 4096" : "-");
      std::fflush(summary_file);
    }
  }
}

// dynamicEDT3D on the small maps only (it keeps ~30 bytes a voxel and propagates from
// every obstacle cell; clamped at 5 m here).
void EdtComparison(const std::vector<double>& sizes, double r) {
  std::printf("\ndynamicEDT3D vs ours on the same maps (obstacle policy; its clamp 5 m)\n");
  std::printf("| size m | voxels | dynamicEDT3D s | ours s | peak MiB (dynamicEDT3D child) | max diff m (n) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  for (double size : sizes) {
    if (size > 60) continue;
    const std::string path = "/tmp/maps_bench_dedt_" + std::to_string(getpid()) + ".bt";
    WriteHills(size, r, path);
    Row ours{};
    InChild([&] {
      const capsule::maps::LoadedMap map = capsule::maps::LoadMap(path);
      const auto t0 = Clock::now();
      const capsule::maps::DistanceField field(map.grid, capsule::maps::UnknownPolicy::kObstacle);
      Row out{};
      out.edt_s = Since(t0);
      return out;
    }, &ours);
    Row theirs{};
    const double peak = InChild([&] { return RunDynamicEdt(path); }, &theirs);
    std::remove(path.c_str());
    std::printf("| %.0f | %lld | %.2f | %.2f | %.0f | %.3f (%lld) |\n", size, theirs.voxels, theirs.edt_s, ours.edt_s,
                peak, theirs.max_diff_m, theirs.compared);
  }
}

// A 2D lidar (0.2 m up, 720 beams, 12 m) rolled along lanes every `lane_m` across the
// hills of `size_m`, a pose every 2 m, written to `path` (in a child, not timed but its
// CPU time reported in the row).
Row WriteSweptHills(double size_m, double resolution_m, double lane_m, const std::string& path) {
  Row row{};
  InChild([&] {
    capsule::maps::ScenarioOptions o;
    o.resolution_m = resolution_m;
    o.size_m = size_m;
    const capsule::maps::VoxelGrid source = capsule::maps::MakeScenario("hills", o);
    const capsule::maps::GroundModel ground(source, capsule::maps::FromRobot(capsule::robot::LoadRobot("")));
    capsule::maps::ScanOptions scan;
    scan.sensors = {capsule::maps::SensorKind::kLidar2d};
    scan.pose_spacing_m = 2.0;
    std::vector<Eigen::Vector3d> run;
    bool forward = true;
    for (double y = lane_m / 2; y < size_m; y += lane_m, forward = !forward) {
      run.emplace_back(forward ? 1.0 : size_m - 1, y, NAN);
      run.emplace_back(forward ? size_m - 1 : 1.0, y, NAN);
    }
    scan.runs = {run};
    const capsule::maps::ScanResult result = capsule::maps::ScanMap(source, ground, scan);
    FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr || std::fwrite(result.bt_bytes.data(), 1, result.bt_bytes.size(), f) != result.bt_bytes.size()) {
      std::exit(1);
    }
    std::fclose(f);
    Row out{};
    out.scan_s = result.seconds;
    out.poses = static_cast<long long>(result.poses);
    return out;
  }, &row);
  return row;
}

// Conditioning of the largest hills map as the lidar sweep made it: load (OctoMap's
// reader, the dense grid) and the conditioning stage, in one child for its peak memory.
void SweepTable(double size_m, double r) {
  const double lane_m = 10.0;
  std::printf("\nconditioning: hills %.0f m at %.2f m mapped by a 2D lidar (0.2 m up, 12 m) on lanes every %.0f m, "
              "a pose every 2 m; CPU times in s, peak resident memory in MiB\n",
              size_m, r, lane_m);
  std::printf("| size m | poses | scan s | file MB | voxels | load s | conditioning s | inferred floor columns | peak MiB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  const std::string path = "/tmp/maps_bench_swept_" + std::to_string(getpid()) + ".bt";
  const Row scan = WriteSweptHills(size_m, r, lane_m, path);
  // The robot file's conditioning rules, read outside the timed part.
  const capsule::maps::GroundRules rules = capsule::maps::FromRobot(capsule::robot::LoadRobot(""));
  Row row{};
  const double peak = InChild([&] {
    Row out{};
    auto t0 = Clock::now();
    capsule::maps::LoadedMap map = capsule::maps::LoadMap(path);
    out.load_s = Since(t0);
    t0 = Clock::now();
    const capsule::maps::ConditionedGrid c = capsule::maps::ConditionMap(rules, &map.grid);
    out.condition_s = Since(t0);
    out.voxels = static_cast<long long>(map.grid.voxel_count());
    out.floor_columns = static_cast<long long>(c.report.floor_columns);
    out.file_mb = FileMegabytes(path);
    return out;
  }, &row);
  std::remove(path.c_str());
  std::printf("| %.0f | %lld | %.1f | %.1f | %lld | %.2f | %.2f | %lld | %.0f |\n", size_m, scan.poses, scan.scan_s,
              row.file_mb, row.voxels, row.load_s, row.condition_s, row.floor_columns, peak);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes{50, 100, 200};
  std::vector<double> given;
  std::string summary;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--summary") == 0 && a + 1 < argc) {
      summary = argv[++a];
    } else if (std::strcmp(argv[a], "--quick") == 0) {
      sizes = {50, 100};
    } else if (std::atof(argv[a]) > 0) {
      given.push_back(std::atof(argv[a]));
    } else {
      std::fprintf(stderr, "maps_bench: unknown argument '%s' (usage: maps_bench [--quick] [--summary FILE] [size_m ...])\n",
                   argv[a]);
      return 2;
    }
  }
  if (!given.empty()) sizes = given;
  std::FILE* summary_file = nullptr;
  if (!summary.empty()) {
    summary_file = std::fopen(summary.c_str(), "a");
    if (summary_file == nullptr) {
      std::fprintf(stderr, "maps_bench: cannot append to %s\n", summary.c_str());
      return 1;
    }
  }
  const double r = 0.1;
  ScaleTable(sizes, r, summary_file);
  EdtComparison(sizes, r);
  SweepTable(*std::max_element(sizes.begin(), sizes.end()), r);
  if (summary_file != nullptr) std::fclose(summary_file);
  return 0;
}
