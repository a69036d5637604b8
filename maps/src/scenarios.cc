#include "capsule/maps/scenarios.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

namespace capsule::maps {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Grid indices [lo, hi) of the voxels whose centres lie in [a_m, b_m) on an axis.
std::pair<int, int> CentreRange(double a_m, double b_m, double r, int min_index) {
  const int lo = static_cast<int>(std::ceil(a_m / r - 0.5 - 1e-9)) - min_index;
  const int hi = static_cast<int>(std::ceil(b_m / r - 0.5 - 1e-9)) - min_index;
  return {lo, hi};
}

class Scene {
 public:
  Scene(double r, double lx_m, double ly_m, double z_floor_m, double z_ceiling_m)
      : r_(r),
        grid_(r, {0, 0, static_cast<int>(std::floor(z_floor_m / r + 1e-9))},
              {std::max(1, static_cast<int>(std::lround(lx_m / r))), std::max(1, static_cast<int>(std::lround(ly_m / r))),
               std::max(1, static_cast<int>(std::lround(z_ceiling_m / r)) -
                               static_cast<int>(std::floor(z_floor_m / r + 1e-9)))}) {}

  // Solid below h(x, y), free above up to the ceiling (the top of the grid).
  void Terrain(const std::function<double(double, double)>& h) {
    const int nz = grid_.nz();
    for (int j = 0; j < grid_.ny(); ++j) {
      for (int i = 0; i < grid_.nx(); ++i) {
        const double height = h(grid_.CentreOf(0, i), grid_.CentreOf(1, j));
        const int solid = std::clamp(CentreRange(-1e9, height, r_, grid_.min_index()[2]).second, 0, nz);
        grid_.FillBox({i, j, 0}, {i + 1, j + 1, solid}, Voxel::kOccupied);
        grid_.FillBox({i, j, solid}, {i + 1, j + 1, nz}, Voxel::kFree);
      }
    }
  }

  // Every voxel whose centre lies in the box becomes `v`.
  void Box(double x0, double x1, double y0, double y1, double z0, double z1, Voxel v) {
    const auto [i0, i1] = CentreRange(x0, x1, r_, grid_.min_index()[0]);
    const auto [j0, j1] = CentreRange(y0, y1, r_, grid_.min_index()[1]);
    const auto [k0, k1] = CentreRange(z0, z1, r_, grid_.min_index()[2]);
    grid_.FillBox({i0, j0, k0}, {i1, j1, k1}, v);
  }

  VoxelGrid Take() { return std::move(grid_); }

 private:
  double r_;
  VoxelGrid grid_;
};

VoxelGrid InclineCliff(double r) {
  // Features (docs/maps.md): start flat z = 0 for x < 3; incline 10 deg from x = 3 to
  // x = 3 + 1 / tan(10 deg) = 8.671; platform z = 1 to the cliff at x = 11; z = 0 beyond.
  const double ramp_start = 3.0, platform_z = 1.0, cliff_x = 11.0;
  const double ramp_end = ramp_start + platform_z / std::tan(10 * kDegToRad);
  Scene s(r, 16.0, 4.0, -0.3, 3.0);
  s.Terrain([=](double x, double) {
    if (x < ramp_start) return 0.0;
    if (x < ramp_end) return (x - ramp_start) * std::tan(10 * kDegToRad);
    if (x < cliff_x) return platform_z;
    return 0.0;
  });
  return s.Take();
}

VoxelGrid Rough(double r, std::uint32_t seed) {
  // Field A (passable): x 1..3, y 0.3..1.3, tiles 0, 2 or 3 cm. Field B (impassable):
  // x 1..3, y 1.7..2.7, tiles 0 or 8 cm. Tiles are 0.1 m squares. Flat z = 0 elsewhere.
  std::mt19937 rng(seed);
  constexpr int kTilesX = 20, kTilesY = 10;
  std::vector<double> a(kTilesX * kTilesY), b(kTilesX * kTilesY);
  // mt19937's output is fixed by the standard (its distributions are not): the maps are
  // the same on every platform.
  auto pick = [&rng] { return static_cast<int>(rng() % 5); };
  for (auto& h : a) {
    const int p = pick();
    h = p < 2 ? 0.0 : (p < 4 ? 0.02 : 0.03);
  }
  for (auto& h : b) h = pick() < 2 ? 0.0 : 0.08;
  Scene s(r, 4.0, 3.0, -0.05, 0.6);
  s.Terrain([&](double x, double y) {
    const int tx = static_cast<int>(std::floor((x - 1.0) / 0.1));
    if (tx < 0 || tx >= kTilesX) return 0.0;
    if (y >= 0.3 && y < 1.3) return a[static_cast<int>(std::floor((y - 0.3) / 0.1)) * kTilesX + tx];
    if (y >= 1.7 && y < 2.7) return b[static_cast<int>(std::floor((y - 1.7) / 0.1)) * kTilesX + tx];
    return 0.0;
  });
  return s.Take();
}

VoxelGrid Wall(double r) {
  // Wall x 14..14.4, full width except the gap y 17..18.5; 2.5 m high; ceiling 4 m.
  Scene s(r, 30.0, 20.0, -0.3, 4.0);
  s.Terrain([](double, double) { return 0.0; });
  s.Box(14.0, 14.4, 0.0, 17.0, 0.0, 2.5, Voxel::kOccupied);
  s.Box(14.0, 14.4, 18.5, 20.0, 0.0, 2.5, Voxel::kOccupied);
  return s.Take();
}

VoxelGrid Building(double r) {
  // Outer walls of x 6..18, y 3..13, 0.3 m thick, up to the roof slab z 6.0..6.3.
  // First floor slab z 3.0..3.3 except the stairwell x 14.4..17.7, y 11.5..12.7.
  // Stairs in the stairwell: 11 steps of 0.3 m rise and 0.3 m run, rising with x.
  // Doors (ground floor): west wall y 7..8.5, z 0..2.2; east wall y 5..6.5.
  // Windows: south wall (y 3..3.3) x 8..9.5 and x 12..13.5 at z 1..2.2 (ground floor)
  // and z 4..5.2 (first floor); north wall (y 12.7..13) x 8..9.5 at z 4..5.2.
  Scene s(r, 24.0, 16.0, -0.3, 8.0);
  s.Terrain([](double, double) { return 0.0; });
  const Voxel o = Voxel::kOccupied, f = Voxel::kFree;
  s.Box(6.0, 18.0, 3.0, 3.3, 0.0, 6.3, o);
  s.Box(6.0, 18.0, 12.7, 13.0, 0.0, 6.3, o);
  s.Box(6.0, 6.3, 3.0, 13.0, 0.0, 6.3, o);
  s.Box(17.7, 18.0, 3.0, 13.0, 0.0, 6.3, o);
  s.Box(6.0, 18.0, 3.0, 13.0, 6.0, 6.3, o);        // roof
  s.Box(6.3, 17.7, 3.3, 12.7, 3.0, 3.3, o);        // first floor slab
  s.Box(14.4, 17.7, 11.5, 12.7, 3.0, 3.3, f);      // stairwell opening
  for (int step = 0; step < 11; ++step) {
    const double x0 = 14.4 + 0.3 * step;
    s.Box(x0, x0 + 0.3, 11.5, 12.7, 0.0, 0.3 * (step + 1), o);
  }
  s.Box(6.0, 6.3, 7.0, 8.5, 0.0, 2.2, f);          // west door
  s.Box(17.7, 18.0, 5.0, 6.5, 0.0, 2.2, f);        // east door
  s.Box(8.0, 9.5, 3.0, 3.3, 1.0, 2.2, f);
  s.Box(12.0, 13.5, 3.0, 3.3, 1.0, 2.2, f);
  s.Box(8.0, 9.5, 3.0, 3.3, 4.0, 5.2, f);
  s.Box(12.0, 13.5, 3.0, 3.3, 4.0, 5.2, f);
  s.Box(8.0, 9.5, 12.7, 13.0, 4.0, 5.2, f);
  return s.Take();
}

VoxelGrid Canyon(double r, std::uint32_t seed) {
  // Channel centre y_c(x) = 8 + 3 sin(2 pi x / 20), 3 m wide (floor z 0), between
  // plateaus at z 6; a 1 x 1 x 1.2 m boulder on the channel floor near x = 20 (its x
  // moves by up to 2 m with the seed). Ceiling 8 m.
  std::mt19937 rng(seed);
  const double boulder_x = 20.0 + 4.0 * (rng() / 4294967296.0) - 2.0;
  auto centre = [](double x) { return 8.0 + 3.0 * std::sin(2 * M_PI * x / 20.0); };
  Scene s(r, 40.0, 16.0, -0.3, 8.0);
  s.Terrain([&](double x, double y) { return std::abs(y - centre(x)) < 1.5 ? 0.0 : 6.0; });
  const double yc = centre(boulder_x);
  s.Box(boulder_x - 0.5, boulder_x + 0.5, yc - 0.5, yc + 0.5, 0.0, 1.2, Voxel::kOccupied);
  return s.Take();
}

// Smooth value noise in [-1, 1]: random lattice values, smoothstep blended.
class ValueNoise {
 public:
  ValueNoise(std::uint32_t seed, int octave) : seed_(seed * 0x9E3779B1u + octave * 0x85EBCA77u) {}
  double operator()(double u, double v) const {
    const double fu = std::floor(u), fv = std::floor(v);
    const int iu = static_cast<int>(fu), iv = static_cast<int>(fv);
    const double su = Smooth(u - fu), sv = Smooth(v - fv);
    const double a = Lattice(iu, iv), b = Lattice(iu + 1, iv);
    const double c = Lattice(iu, iv + 1), d = Lattice(iu + 1, iv + 1);
    return (a * (1 - su) + b * su) * (1 - sv) + (c * (1 - su) + d * su) * sv;
  }

 private:
  static double Smooth(double t) { return t * t * (3 - 2 * t); }
  double Lattice(int i, int j) const {
    std::uint32_t h = seed_ ^ (static_cast<std::uint32_t>(i) * 0x27d4eb2du) ^ (static_cast<std::uint32_t>(j) * 0x165667b1u);
    h ^= h >> 15;
    h *= 0x2c1b3c6du;
    h ^= h >> 12;
    h *= 0x297a2d39u;
    h ^= h >> 15;
    return h / 2147483647.5 - 1.0;
  }
  std::uint32_t seed_;
};

VoxelGrid Hills(double r, double size_m, std::uint32_t seed) {
  // h = 1.9 + 1.2 n(x/16) + 0.5 n(x/8) + 0.2 n(x/4), n value noise in [-1, 1]:
  // heights 0 .. 3.8 m, grades up to about 15 degrees. Ceiling 2 m above the highest point.
  const ValueNoise n1(seed, 1), n2(seed, 2), n3(seed, 3);
  auto h = [&](double x, double y) {
    return 1.9 + 1.2 * n1(x / 16, y / 16) + 0.5 * n2(x / 8, y / 8) + 0.2 * n3(x / 4, y / 4);
  };
  Scene s(r, size_m, size_m, -0.3, 3.8 + 2.0);
  s.Terrain(h);
  return s.Take();
}

}  // namespace

const std::vector<std::string>& ScenarioNames() {
  static const std::vector<std::string> names{"incline_cliff", "rough", "wall", "building", "canyon", "hills"};
  return names;
}

double DefaultResolution(const std::string& scenario) {
  if (scenario == "incline_cliff") return 0.05;
  if (scenario == "rough") return 0.01;
  if (std::find(ScenarioNames().begin(), ScenarioNames().end(), scenario) == ScenarioNames().end()) {
    throw ScenarioError("unknown scenario '" + scenario + "'");
  }
  return 0.1;
}

VoxelGrid MakeScenario(const std::string& scenario, const ScenarioOptions& options) {
  const auto& names = ScenarioNames();
  if (std::find(names.begin(), names.end(), scenario) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw ScenarioError("unknown scenario '" + scenario + "' (known: " + list + ")");
  }
  const double r = options.resolution_m.value_or(DefaultResolution(scenario));
  if (!(r >= 0.005 && r <= 1.0)) {
    throw ScenarioError("--resolution " + std::to_string(r) + " m is outside [0.005, 1] m");
  }
  if (options.size_m && scenario != "hills") throw ScenarioError("--size applies to the hills scenario only");
  const double size = options.size_m.value_or(50.0);
  if (!(size >= 2.0 && size <= 1000.0)) throw ScenarioError("--size " + std::to_string(size) + " m is outside [2, 1000] m");
  const double voxels = (scenario == "hills" ? size * size * 6.1 : 0) / (r * r * r);
  if (voxels > 3e9) throw ScenarioError("hills of " + std::to_string(size) + " m at this resolution exceed 3e9 voxels");
  if (scenario == "incline_cliff") return InclineCliff(r);
  if (scenario == "rough") return Rough(r, options.seed);
  if (scenario == "wall") return Wall(r);
  if (scenario == "building") return Building(r);
  if (scenario == "canyon") return Canyon(r, options.seed);
  return Hills(r, size, options.seed);
}

}  // namespace capsule::maps
