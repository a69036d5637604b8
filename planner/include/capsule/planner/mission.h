// A mission: a map, a robot, a start and a goal in, a formats::Plan (formats/plan.h) out. Resolves the
// endpoints, builds the map models once, runs the chosen planner (the exact lattice,
// or an OMPL planner over the hybrid world), shortens the path (ShortenPlan) and
// prices the result with the cost model.
//
// Endpoints (map frame W, metres):
//   (x, y)     on the highest traversable surface of the column holding (x, y);
//   (x, y, z)  the robot centre there: snapped to the surface under it when one lies
//              within kSnapBelowM below the point and is traversable (rolling), else a
//              point in the air, snapped to the nearest air-lattice node within
//              2 air spacings.
// Anything else (outside the map, inside an obstacle or inside unobserved space, no
// traversable surface where rolling is required, too close to obstacles to fly) is a
// MissionInputError saying which endpoint and why. A 3D endpoint moved by more than a
// voxel to its node is reported in MissionResult::notes with the distance.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/maps/map_models.h"
#include "capsule/maps/voxel_grid.h"
#include "capsule/planner/cost_model.h"
#include "capsule/planner/hybrid_world.h"
#include "capsule/planner/lattice.h"
#include "capsule/planner/plan.h"
#include "capsule/planner/sampling_planner.h"
#include "capsule/robot/robot.h"

namespace capsule::planner {

constexpr double kSnapBelowM = 0.5;

class MissionInputError : public InputError {
 public:
  using InputError::InputError;
};

struct MissionRequest {
  std::vector<double> start;   // 2 or 3 coordinates [m]
  std::vector<double> goal;    // 2 or 3 coordinates [m]
  std::vector<QuietZone> quiet;
  // "lattice" or one of SamplingPlannerNames() (an OMPL planner).
  std::string planner = "lattice";
  // Lattice: unlimited when empty. OMPL: sampling.time_limit_s when empty.
  std::optional<double> time_limit_s;
  LatticeOptions lattice;
  // OMPL planners: seed, iteration budget, sampling mix, progress (planner and time
  // limit come from the fields above).
  SamplingOptions sampling;
  // Also plan a pure flight: take off at the start, fly, land at the goal (rolling only
  // within 1.5 air spacings of them, to reach the air sub-lattice). A time limit then
  // covers both: an OMPL planner gets (1 - pure_flight_share) of it for the mission and
  // the pure flight the rest; the lattice searches share one deadline (the pure flight
  // gets what the mission search left).
  bool compare_pure_flight = true;
  double pure_flight_share = 0.25;
  // Shorten wheel and flight segments (ShortenPlan) after the search.
  bool shorten = true;
};

struct MissionResult {
  formats::Plan plan;              // status solved or no_path
  SearchResult search;                      // the lattice search (lattice planner)
  std::optional<SamplingResult> sampling;   // the OMPL search (OMPL planners)
  std::string tried;               // what was tried (for a no_path outcome)
  std::optional<double> pure_flight_objective;  // J of the best pure flight, when one exists
  std::optional<formats::PlanTotal> pure_flight_total;
  // The best pure roll (the lattice without take-off edges, shortened), when the lattice
  // planner searched it to the end for a plan that flies (CompareRollingOnLattice):
  // pure_roll_searched, and its total when one exists.
  bool pure_roll_searched = false;
  std::optional<formats::PlanTotal> pure_roll_total;
  // Things a user should know about the inputs (an endpoint snapped by more than a voxel).
  std::vector<std::string> notes;
  std::string Summary() const;     // a few lines for people
};

struct Endpoint {
  NodeId node;
  formats::Mode mode;         // kWheel or kAir
  Eigen::Vector3d p_W;       // robot centre at the snapped node
  std::string note;          // set when a 3D endpoint moved by more than a voxel
};

class MissionPlanner {
 public:
  // Conditions a copy of `grid` and builds its ground model and distance field
  // (maps::BuildMapModels under the robot's rules). Throws maps::MapFileError naming
  // `map_name` for a grid without ground, and MissionInputError for planning values of
  // the robot the cost model cannot use.
  MissionPlanner(const maps::VoxelGrid& grid, const robot::Robot& robot, std::string map_name);
  // Plans on models already built (maps::LoadMapModels or BuildMapModels with the robot's
  // rules); they must hold a distance field (std::invalid_argument otherwise).
  // MissionInputError as above.
  MissionPlanner(maps::MapModels models, const robot::Robot& robot, std::string map_name);
  MissionPlanner(const MissionPlanner&) = delete;  // ground_ and field_ refer into models_
  MissionPlanner& operator=(const MissionPlanner&) = delete;

  const maps::GroundModel& ground() const { return models_.ground; }
  const maps::DistanceField& field() const { return *models_.field; }
  const maps::MapModels& models() const { return models_; }
  const CostModel& model() const { return model_; }

  // Throws MissionInputError naming `what` ("start" or "goal").
  Endpoint Resolve(const std::vector<double>& coords, const Lattice& lattice, const std::string& what) const;

  // Throws MissionInputError for bad endpoints or an unknown planner.
  MissionResult Run(const MissionRequest& request,
                    const std::function<void(const SearchProgress&)>& progress = {}) const;

 private:
  MissionResult RunSampling(const MissionRequest& request, const Endpoint& start, const Endpoint& goal) const;
  // The lattice's pure flight from start to goal under `options` (ComparePureFlight).
  void ComparePureFlightOnLattice(const MissionRequest& request, const Endpoint& start, const Endpoint& goal,
                                  const SearchOptions& options, const HybridWorld& world,
                                  MissionResult* result) const;
  // The lattice's best pure roll from start to goal under `options`, which becomes the
  // plan when the plan flies and the roll costs less at the plan's prices (KeepCheaperRoll).
  void CompareRollingOnLattice(const MissionRequest& request, const Endpoint& start, const Endpoint& goal,
                               const SearchOptions& options, const HybridWorld& world, MissionResult* result) const;
  // What column (x, y) holds, for a message about an endpoint without a surface.
  std::string ColumnStory(double x_m, double y_m) const;
  // Why the 3D point p_W has a negative distance: inside an obstacle or unobserved space.
  std::string InsideStory(const Eigen::Vector3d& p_W) const;

  maps::MapModels models_;
  const maps::GroundModel& ground_;
  const maps::DistanceField& field_;
  CostModel model_;
  std::string map_name_;
};

// Turns a lattice path into plan segments (wheel runs, take-offs, flights, landings),
// drops waypoints on straight runs (which changes no cost) and prices them.
formats::Plan PlanFromPath(const Lattice& lattice, const CostModel& model, const SearchResult& path);

// Shortcuts each air segment greedily: from waypoint i, the farthest j whose straight
// piece is collision-free for a ball of the lattice's robot radius R (the conservative
// swept check of maps/collision.h), keeps the quiet zones and costs no more than the
// pieces it replaces; then reprices. Never increases the cost, never breaks validity.
// Take-off and landing points (the ends of each air segment) stay.
void ShortenFlights(const maps::DistanceField& field, const Lattice& lattice, const CostModel& model,
                    const std::vector<QuietZone>& quiet, formats::Plan* plan);

// Shortens every wheel and air segment of a plan in the hybrid world (hybrid_world.h):
//   wheel  from waypoint i, extend j = i + 2, i + 3, ... while the straight rolling
//          motion w_i -> w_j (following the surface, joined columns, quiet zones) is
//          valid and costs no more than the waypoints it replaces; replace them by the
//          motion's waypoints of the last j that passed;
//   air    from waypoint i, the farthest j whose straight flight keeps clearance R and
//          the quiet zones (HybridWorld::FlightFree) and costs no more.
// Segment ends (take-off and landing points, start and goal) stay. Every replacement
// is valid and costs no more than what it replaces, so the plan's objective never
// rises; then reprices. Waypoints that are not valid states of the world (a lattice
// wheel waypoint always is) are left as they are.
void ShortenPlan(const HybridWorld& world, formats::Plan* plan);

// A Plan from the motion pieces of a path (PathPieces), priced.
formats::Plan PlanFromPieces(const CostModel& model, const std::vector<MotionPiece>& pieces);

}  // namespace capsule::planner
