#include "air_pull_down.h"

#include <utility>

#include "capsule/planner/cost_model.h"

namespace capsule::planner {
namespace {

using formats::Mode;

// Points added inside each piece before the search, so that a corner can bend (a climb
// that rises beside an obstacle before it crosses the edge).
constexpr int kPieceSplits = 4;
constexpr double kFirstStepM = 0.2;
constexpr double kLastStepM = 0.01;
// Passes over the waypoints at one step length, at most (each pass that moves nothing
// ends the step length sooner).
constexpr int kMaxPasses = 40;
// A move must lower the objective by more than this (J): rounding is no gain.
constexpr double kMinGainJ = 1e-9;

}  // namespace

void PullDownAir(const HybridWorld& world, std::vector<Eigen::Vector3d>* waypoints) {
  if (waypoints->size() < 2) return;
  std::vector<Eigen::Vector3d> w{waypoints->front()};
  for (std::size_t k = 1; k < waypoints->size(); ++k) {
    const Eigen::Vector3d &a = (*waypoints)[k - 1], &b = (*waypoints)[k];
    for (int q = 1; q <= kPieceSplits; ++q) w.push_back(a + (b - a) * (double(q) / kPieceSplits));
  }
  const CostModel& model = world.model();
  auto around = [&](std::size_t k, const Eigen::Vector3d& q) {
    return model.Objective(model.Piece(Mode::kAir, w[k - 1], q)) + model.Objective(model.Piece(Mode::kAir, q, w[k + 1]));
  };
  const Eigen::Vector3d steps[6] = {-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                    Eigen::Vector3d::UnitY(),  -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  for (double s = kFirstStepM; s >= kLastStepM * (1 - 1e-9); s /= 2) {
    bool moved = true;
    for (int pass = 0; moved && pass < kMaxPasses; ++pass) {
      moved = false;
      for (std::size_t k = 1; k + 1 < w.size(); ++k) {
        const double now = around(k, w[k]);
        for (const Eigen::Vector3d& step : steps) {
          const Eigen::Vector3d q = w[k] + s * step;
          if (around(k, q) >= now - kMinGainJ) continue;
          if (!world.FlightFree(w[k - 1], q) || !world.FlightFree(q, w[k + 1])) continue;
          w[k] = q;
          moved = true;
          break;
        }
      }
    }
  }
  *waypoints = std::move(w);
}

}  // namespace capsule::planner
