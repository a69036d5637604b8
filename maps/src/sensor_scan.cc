#include "capsule/maps/sensor_scan.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "capsule/formats/enum_names.h"
#include "capsule/maps/map_file.h"

namespace capsule::maps {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDegToRad = M_PI / 180.0;
constexpr int kKeyOffset = 32768;  // OctoMap key of global voxel index 0

constexpr double kGroundFilterM = 0.04;  // octomap_server's ground_filter/distance

struct Pose {
  Eigen::Vector3d p_W;   // sensor origin
  double yaw = 0;        // heading of x_S in W
  // The plane the robot stands on, z = ground[0] + ground[1] (x - x) + ground[2] (y - y)
  // about the pose's (x, y); none over a void.
  std::optional<Eigen::Vector3d> ground;
};

// Distance along the unit direction d from o to the first occupied voxel of g, when one
// lies within max_m (Amanatides and Woo's voxel walk; the box outside counts as empty).
std::optional<double> CastRay(const VoxelGrid& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_m) {
  const double r = g.resolution_m();
  const auto lo = g.min_m(), hi = g.max_m();
  // Clip [0, max_m] to the box (slabs).
  double t0 = 0, t1 = max_m;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] >= hi[a]) return std::nullopt;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return std::nullopt;
  const Eigen::Vector3d start = o + d * (t0 + 1e-9);
  std::array<int, 3> v{}, step{};
  std::array<double, 3> t_max{}, t_delta{};
  for (int a = 0; a < 3; ++a) {
    v[a] = std::clamp(g.CellOf(a, start[a]), 0, g.size()[a] - 1);
    step[a] = d[a] > 0 ? 1 : -1;
    const double boundary = (g.min_index()[a] + v[a] + (d[a] > 0 ? 1 : 0)) * r;
    t_max[a] = std::abs(d[a]) < 1e-12 ? kInf : (boundary - o[a]) / d[a];
    t_delta[a] = std::abs(d[a]) < 1e-12 ? kInf : r / std::abs(d[a]);
  }
  double t = t0;
  while (t <= t1) {
    if (g.at(v[0], v[1], v[2]) == Voxel::kOccupied) return t;
    const int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    t = t_max[a];
    t_max[a] += t_delta[a];
    v[a] += step[a];
    if (v[a] < 0 || v[a] >= g.size()[a]) return std::nullopt;
  }
  return std::nullopt;
}

// Where the ray from o along d leaves the box of g, at most max_m away.
double BoxExit(const VoxelGrid& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_m) {
  const auto lo = g.min_m(), hi = g.max_m();
  double t1 = max_m;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) continue;
    t1 = std::min(t1, std::max((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]));
  }
  return std::max(0.0, t1);
}

// The points every `spacing` along a run, each with the heading of its segment.
std::vector<std::pair<Eigen::Vector3d, double>> PointsAlong(const std::vector<Eigen::Vector3d>& run, double spacing) {
  std::vector<std::pair<Eigen::Vector3d, double>> out;
  double yaw = 0;
  for (std::size_t w = 0; w + 1 < run.size(); ++w) {
    const Eigen::Vector3d a = run[w], b = run[w + 1];
    const double len = std::hypot(b.x() - a.x(), b.y() - a.y());
    if (len > 0) yaw = std::atan2(b.y() - a.y(), b.x() - a.x());
    const int n = std::max(1, static_cast<int>(std::ceil(len / spacing)));
    for (int s = 0; s < n; ++s) out.emplace_back(a + (static_cast<double>(s) / n) * (b - a), yaw);
  }
  out.emplace_back(run.back(), yaw);
  return out;
}

// p moved by a thousandth of a voxel off any voxel face it lies on. A sensor on a face
// (a lidar 0.2 m above a surface at a multiple of 0.05 m, a lane at y = 2 m) casts rays
// along the face, and OctoMap, which rounds the origin to float, would walk them through
// the voxels on the other side of it than the cast did: through the ground.
Eigen::Vector3d OffVoxelFaces(Eigen::Vector3d p, double r) {
  for (int a = 0; a < 3; ++a) {
    const double cells = p[a] / r;
    if (std::abs(cells - std::round(cells)) < 1e-3) p[a] = (std::round(cells) + 1e-3) * r;
  }
  return p;
}

// Poses every `spacing` along each run (module comment: ground-following waypoints).
std::vector<Pose> PosesAlong(const ScanOptions& o, const GroundModel& ground) {
  std::vector<Pose> poses;
  for (const auto& run : o.runs) {
    std::optional<double> ground_z;  // the previous pose's ground
    for (const auto& [p, yaw] : PointsAlong(run, o.pose_spacing_m)) {
      // The surface nearest in height to the previous ground (the sensor's own height for a
      // flying pose), else the highest.
      std::optional<double> h;
      std::optional<SurfaceId> under;
      const std::optional<double> ref = std::isnan(p.z()) ? ground_z : std::optional<double>(p.z() - o.mount_height_m);
      for (const SurfaceId id : ground.SurfacesAt(p.x(), p.y())) {
        const double z = ground.surface(id).height_m;
        if (!h || (ref ? std::abs(z - *ref) < std::abs(*h - *ref) : z > *h)) {
          h = z;
          under = id;
        }
      }
      Pose pose;
      pose.yaw = yaw;
      if (under) {
        const Surface& surf = ground.surface(*under);
        pose.ground = Eigen::Vector3d(surf.height_m, surf.gradient_x, surf.gradient_y);
      }
      if (std::isnan(p.z())) {
        if (!h) continue;  // no ground here: no pose
        ground_z = h;
        pose.p_W = Eigen::Vector3d(p.x(), p.y(), *h + o.mount_height_m);
      } else {
        pose.p_W = p;
      }
      pose.p_W = OffVoxelFaces(pose.p_W, ground.resolution_m());
      poses.push_back(pose);
    }
  }
  return poses;
}

// Unit ray directions of a sensor in its own frame (x forward, y left, z up).
std::vector<Eigen::Vector3d> LidarRays(const ScanOptions& o) {
  std::vector<Eigen::Vector3d> rays;
  for (int b = 0; b < o.lidar_beams; ++b) {
    const double a = 2 * M_PI * b / o.lidar_beams;
    rays.emplace_back(std::cos(a), std::sin(a), 0.0);
  }
  return rays;
}

std::vector<Eigen::Vector3d> DepthRays(const ScanOptions& o) {
  std::vector<Eigen::Vector3d> rays;
  const double fx = 0.5 * o.depth_width_px / std::tan(0.5 * o.depth_hfov_deg * kDegToRad);
  const double fy = 0.5 * o.depth_height_px / std::tan(0.5 * o.depth_vfov_deg * kDegToRad);
  for (int v = o.depth_decimation / 2; v < o.depth_height_px; v += o.depth_decimation) {
    for (int u = o.depth_decimation / 2; u < o.depth_width_px; u += o.depth_decimation) {
      const double xn = (u + 0.5 - 0.5 * o.depth_width_px) / fx;
      const double yn = (v + 0.5 - 0.5 * o.depth_height_px) / fy;
      rays.push_back(Eigen::Vector3d(1.0, -xn, -yn).normalized());
    }
  }
  return rays;
}

class Scanner {
 public:
  Scanner(const VoxelGrid& source, const ScanOptions& o)
      : source_(source), o_(o), tree_(source.resolution_m()), rng_(o.seed), lidar_(LidarRays(o)), depth_(DepthRays(o)) {}

  void Scan(const Pose& pose) {
    for (SensorKind kind : o_.sensors) {
      if (kind == SensorKind::kLidar2d) Insert(pose, lidar_, o_.lidar_min_range_m, o_.lidar_max_range_m, false);
      if (kind == SensorKind::kDepth) Insert(pose, depth_, o_.depth_min_range_m, o_.depth_max_range_m, true);
    }
  }

  // Every surface voxel of the source, kept with probability (r / spacing)^2.
  void SamplePoints() {
    const double r = source_.resolution_m();
    const double keep = std::min(1.0, std::pow(r / o_.point_spacing_m, 2));
    std::uniform_real_distribution<double> u01(0, 1);
    std::normal_distribution<double> noise(0, std::max(o_.range_noise_m, 1e-12));
    static const int kSix[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int j = 0; j < source_.ny(); ++j) {
      for (int i = 0; i < source_.nx(); ++i) {
        for (int k = 0; k < source_.nz(); ++k) {
          if (source_.at(i, j, k) != Voxel::kOccupied) continue;
          bool surface = false;
          for (const auto& d : kSix) surface |= source_.StateOrUnknown(i + d[0], j + d[1], k + d[2]) == Voxel::kFree;
          if (!surface || u01(rng_) >= keep) continue;
          Eigen::Vector3d p(source_.CentreOf(0, i), source_.CentreOf(1, j), source_.CentreOf(2, k));
          if (o_.range_noise_m > 0) p += Eigen::Vector3d(noise(rng_), noise(rng_), noise(rng_));
          tree_.updateNode(octomap::point3d(p.x(), p.y(), p.z()), true, true);
          ++result_.points;
        }
      }
    }
  }

  ScanResult Finish() {
    tree_.updateInnerOccupancy();
    VoxelGrid crop(source_.resolution_m(), source_.min_index(), source_.size());
    for (auto it = tree_.begin_leafs(), end = tree_.end_leafs(); it != end; ++it) {
      const int cells = 1 << (16 - static_cast<int>(it.getDepth()));
      const octomap::OcTreeKey key = it.getIndexKey();
      std::array<int, 3> a0{}, a1{};
      for (int a = 0; a < 3; ++a) {
        a0[a] = static_cast<int>(key[a]) - kKeyOffset - source_.min_index()[a];
        a1[a] = a0[a] + cells;
      }
      crop.FillBox(a0, a1, tree_.isNodeOccupied(*it) ? Voxel::kOccupied : Voxel::kFree);
    }
    result_.bt_bytes = MapToBtBytes(crop);
    return std::move(result_);
  }

  ScanResult& result() { return result_; }

 private:
  // One sensor's rays from `pose`, as one point cloud into the tree.
  void Insert(const Pose& pose, const std::vector<Eigen::Vector3d>& rays_S, double min_m, double max_m, bool camera) {
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    octomap::Pointcloud cloud;
    cloud.reserve(rays_S.size());
    std::normal_distribution<double> noise(0, 1);
    for (const Eigen::Vector3d& q : rays_S) {
      const Eigen::Vector3d d(c * q.x() - s * q.y(), s * q.x() + c * q.y(), q.z());
      ++result_.rays;
      const std::optional<double> hit = CastRay(source_, pose.p_W, d, max_m);
      if (!hit) {
        // A max-range reading: free to max_m, no occupied end. What lies outside the
        // source's box is cropped, so the free ray ends where it leaves the box.
        ClearTo(pose.p_W, pose.p_W + BoxExit(source_, pose.p_W, d, max_m) * d);
        ++result_.max_range_rays;
        continue;
      }
      const double sigma = camera ? o_.range_noise_m * std::pow(*hit * q.x(), 2) : o_.range_noise_m;
      const double range = *hit + 1e-4 * source_.resolution_m() + (sigma > 0 ? sigma * noise(rng_) : 0.0);
      if (range < min_m) continue;  // too close: no reading
      const Eigen::Vector3d p = pose.p_W + range * d;
      if (camera && OnGround(pose, p)) {
        ClearTo(pose.p_W, p);
        ++result_.ground_points;
        continue;
      }
      ++result_.points;
      cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
    }
    // The pose's cleared rays once each key, then its points (occupied ends win).
    for (const octomap::OcTreeKey& key : free_keys_) tree_.updateNode(key, false, true);
    free_keys_.clear();
    const octomap::point3d origin(pose.p_W.x(), pose.p_W.y(), pose.p_W.z());
    tree_.insertPointCloud(cloud, origin, max_m, true, false);
  }

  // Within kGroundFilterM of the plane the robot stands on (the camera's ground filter).
  static bool OnGround(const Pose& pose, const Eigen::Vector3d& p) {
    if (!pose.ground) return false;
    const Eigen::Vector3d& g = *pose.ground;
    const double z = g[0] + g[1] * (p.x() - pose.p_W.x()) + g[2] * (p.y() - pose.p_W.y());
    return std::abs(p.z() - z) <= kGroundFilterM;
  }

  // Free space along the ray from `from` to `to`, the voxel of `to` left as it is (a
  // ground point, as octomap_server inserts the points of its ground filter; a max-range
  // reading's end at the box); applied once a key at the end of the pose.
  void ClearTo(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    if (!tree_.computeRayKeys(octomap::point3d(from.x(), from.y(), from.z()), octomap::point3d(to.x(), to.y(), to.z()),
                              ray_)) {
      return;
    }
    free_keys_.insert(ray_.begin(), ray_.end());
  }

  const VoxelGrid& source_;
  const ScanOptions& o_;
  octomap::OcTree tree_;
  std::mt19937 rng_;
  const std::vector<Eigen::Vector3d> lidar_;
  const std::vector<Eigen::Vector3d> depth_;
  octomap::KeyRay ray_;
  octomap::KeySet free_keys_;
  ScanResult result_;
};

void Check(const ScanOptions& o) {
  if (o.sensors.empty()) throw std::invalid_argument("scan: no sensor given");
  const bool rays = std::any_of(o.sensors.begin(), o.sensors.end(), [](SensorKind k) { return k != SensorKind::kPoints; });
  if (rays && o.runs.empty()) throw std::invalid_argument("scan: a lidar or depth camera needs a path (--path)");
  for (const auto& run : o.runs) {
    if (run.empty()) throw std::invalid_argument("scan: a path run without waypoints");
  }
  auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string("scan: ") + what + " must be > 0");
  };
  positive(o.pose_spacing_m, "the pose spacing");
  positive(o.lidar_max_range_m, "the lidar's range");
  positive(o.depth_max_range_m, "the camera's range");
  positive(o.point_spacing_m, "the point spacing");
  if (!(o.mount_height_m >= 0)) throw std::invalid_argument("scan: the mount height must be >= 0");
  if (!(o.range_noise_m >= 0)) throw std::invalid_argument("scan: the range noise must be >= 0");
  if (o.lidar_beams < 1 || o.depth_decimation < 1) throw std::invalid_argument("scan: beams and decimation >= 1");
}

}  // namespace

constexpr formats::EnumNames<SensorKind, 3> kSensorKindNames{{
    {SensorKind::kLidar2d, "lidar2d"}, {SensorKind::kDepth, "depth"}, {SensorKind::kPoints, "points"}}};

const char* ToString(SensorKind kind) { return formats::NameOf(kSensorKindNames, kind, "?"); }

SensorKind SensorKindFromName(const std::string& name) {
  if (const std::optional<SensorKind> kind = formats::ValueOf(kSensorKindNames, name)) return *kind;
  throw std::invalid_argument("unknown sensor '" + name + "' (known: " + formats::NameList(kSensorKindNames, "", ", ") + ")");
}

std::string ScanResult::Summary() const {
  std::ostringstream s;
  s << "scan: " << poses << " poses, " << rays << " rays, " << points << " points, " << ground_points
    << " ground points (cleared), " << max_range_rays << " max-range readings, " << bt_bytes.size() << " bytes, "
    << seconds << " s CPU";
  return s.str();
}

ScanResult ScanMap(const VoxelGrid& source, const GroundModel& ground, const ScanOptions& options) {
  Check(options);
  const std::clock_t c0 = std::clock();
  Scanner scanner(source, options);
  const std::vector<Pose> poses = PosesAlong(options, ground);
  const bool rays = std::any_of(options.sensors.begin(), options.sensors.end(),
                                [](SensorKind k) { return k != SensorKind::kPoints; });
  if (rays && poses.empty()) throw std::invalid_argument("scan: no pose of the path lies over the map's ground");
  double last_report = 0;
  auto seconds = [c0] { return static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC; };
  if (rays) {
    for (std::size_t n = 0; n < poses.size(); ++n) {
      scanner.Scan(poses[n]);
      if (options.progress && seconds() - last_report >= 1.0) {
        last_report = seconds();
        options.progress(n + 1, poses.size(), last_report);
      }
    }
    scanner.result().poses = poses.size();
  }
  if (std::find(options.sensors.begin(), options.sensors.end(), SensorKind::kPoints) != options.sensors.end()) {
    scanner.SamplePoints();
  }
  ScanResult result = scanner.Finish();
  result.seconds = seconds();
  return result;
}

}  // namespace capsule::maps
