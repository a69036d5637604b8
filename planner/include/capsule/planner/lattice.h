// The exact reference planner: A* over the mode-augmented lattice, with the cost model
// of cost_model.h as edge costs.
//
// Nodes
//   wheel  a traversable surface of the ground model (one per column and level); the
//          robot's centre is wheel_radius_m above the column centre's surface height.
//   air    a voxel centre on the sub-lattice of spacing s = air_stride r, fixed in W:
//          through the voxel that holds W's point (0, 0, c), c the wide clearance
//          below (or through LatticeOptions::air_origin_W), whose exact field
//          distance is
//            D(c) >= R + s r sqrt(3) / 2 + r sqrt(3) / 2,
//          R = capsule radius + half axis (the robot at any yaw, margin included). A
//          point of an edge lies within s r sqrt(3) / 2 of an end, and a blocked cube
//          within r sqrt(3) / 2 of its centre, so a straight edge between two air nodes
//          keeps the robot clear (D is 1-Lipschitz): a *wide* node. With narrow
//          passages on (LatticeOptions::narrow_passages), every voxel centre, on the
//          sub-lattice or not, where only the robot itself fits
//            R + r sqrt(3) / 2 <= D(c) < R + s r sqrt(3) / 2 + r sqrt(3) / 2
//          is a *narrow* node too: a local lattice of spacing r in the free space too
//          tight for the wide nodes (a door, a window), whose edges are swept with the
//          field's conservative bound for the ball of radius R (maps/collision.h).
//          Take-off, landing and 3D start and goal nodes are wide nodes.
// Edges (implicit: generated when a node is expanded, never stored)
//   wheel-wheel  the 8 neighbours the ground model joins, and the 8 knight moves
//                (+-1, +-2), (+-2, +-1) when both cells the straight line crosses join
//                both ends (16-connected); cost: rolling piece between the centres;
//   air-air      the 26 neighbours on the sub-lattice, both ends wide nodes; with
//                narrow passages also (swept) a wide node to a narrow node within s
//                voxels on each axis (and back), and a narrow node to its 26 narrow
//                neighbours at spacing r; flying piece;
//   take-off     from a wheel node in a sub-lattice column to the lowest air node above
//                it, at most max_rise_m higher, when every voxel between is free with
//                D >= min(R, height above the surface) - r; cost: take-off (fixed part
//                plus the flying rise);
//   landing      the reverse edge, from that air node down to the same wheel node.
// Quiet zones make an edge invalid when any point of it comes closer to an observer
// than the mode's d_min (cost_model.h). Costs are >= 0 and the A* heuristic
//   h(n) = min(wheel, air objective per metre) |p_n - p_goal|
// never overestimates, so the first time the goal is popped its cost is optimal on this
// lattice.
//
// Memory: one hash-map entry for every node reached (the lattice itself is implicit).
// Not thread-safe during a search (one Lattice per thread); the const queries are.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "capsule/maps/collision.h"
#include "capsule/maps/distance_field.h"
#include "capsule/maps/ground_model.h"
#include "capsule/planner/cost_model.h"

namespace capsule::planner {

enum class NarrowPassages { kOff, kFallback, kOn };
const char* ToString(NarrowPassages narrow);
// "off", "fallback" or "on"; std::invalid_argument naming the known values otherwise.
NarrowPassages ParseNarrowPassages(const std::string& text);

struct LatticeOptions {
  int air_stride = 2;        // air sub-lattice spacing in voxels
  double max_rise_m = 1.5;   // highest take-off/landing rise from the ground pose [m]
  bool roll = true;          // false: no rolling except near roll_near (pure flight)
  // With roll false: rolling edges whose both ends lie within roll_near_radius_m of one
  // of these points stay (to reach the air sub-lattice from a start or goal cell).
  std::vector<Eigen::Vector3d> roll_near;
  double roll_near_radius_m = 0;
  bool fly = true;           // false: no take-off edges (pure rolling)
  // A point of W whose voxel lies on the air sub-lattice. Unset: (0, 0, c) with c the
  // wide nodes' clearance (Lattice::air_layer_origin_W), so the air layers lie at the
  // same places of W whatever box a map's grid covers (two maps of one place plan on the
  // same layers), and over a floor at z = 0 the lowest layer is the lowest voxel centre
  // clear of it (incline_cliff: 0.525 m, 0.385 m above the ground pose).
  std::optional<Eigen::Vector3d> air_origin_W;
  // Narrow nodes (a local air lattice of spacing r where only the robot fits, each edge
  // swept): kOff never; kOn always; kFallback (the default) only in a second search when
  // the wide nodes alone hold no path between start and goal (MissionPlanner). Always on,
  // the lattice also flies close past everything (the incline_cliff plan 2202.5 ->
  // 2139.3 J down the cliff face) at 10 to 40 times the search time; as a fallback every
  // plan that exists without them is unchanged, and a door narrower than the wide
  // clearance is passed (docs/planner.md, "The lattice reference").
  NarrowPassages narrow_passages = NarrowPassages::kFallback;
};

// The air spacing `capsule plan` and `capsule mission` use on a map of voxel size
// `resolution_m` unless told otherwise: about 0.2 m, round(0.2 m / resolution) voxels,
// at least 1 (a finer air lattice costs memory and time for little gain in cost).
int DefaultAirStride(double resolution_m);

// Node identifier: a wheel node is its SurfaceId value; an air node has the top bit set
// and the grid voxel index below it.
using NodeId = std::uint64_t;

struct LatticeEdge {
  NodeId to;
  formats::Mode mode;  // wheel, takeoff, air or landing
  double cost;    // objective J of the edge
};

class Lattice {
 public:
  // Keeps references to ground, field and model: they must outlive the lattice.
  Lattice(const maps::GroundModel& ground, const maps::DistanceField& field, const CostModel& model,
          std::vector<QuietZone> quiet, const LatticeOptions& options);

  const LatticeOptions& options() const { return options_; }
  double air_clearance_m() const { return air_clearance_m_; }
  // The least field distance of a narrow node (air_clearance_m() without narrow passages).
  double narrow_clearance_m() const { return narrow_clearance_m_; }
  // Whether this lattice holds narrow nodes (narrow_passages kOn).
  bool narrow() const { return options_.narrow_passages == NarrowPassages::kOn; }
  double robot_radius_m() const { return robot_radius_m_; }
  // The point of W whose voxel lies on the air sub-lattice when
  // LatticeOptions::air_origin_W is unset: (0, 0, air_clearance_m()). Over a floor at
  // z = 0 (its top voxel centre r / 2 below) that voxel's centre is the lowest clear of
  // the floor (the one above it when the clearance is a multiple of r).
  Eigen::Vector3d air_layer_origin_W() const;
  // min(wheel, air) objective per metre: the A* heuristic's factor.
  double heuristic_per_metre() const;

  static bool IsAir(NodeId n) { return (n >> 63) != 0; }
  NodeId WheelNode(maps::SurfaceId id) const { return id.value; }
  // The air node of grid voxel (i, j, k) (need not be valid).
  NodeId AirNode(int i, int j, int k) const;
  // A wide air node; a narrow one; a narrow or wide one.
  bool AirValid(NodeId n) const;
  bool AirNarrow(NodeId n) const;
  bool AirFits(NodeId n) const;
  bool WheelValid(NodeId n) const;
  // Robot centre at the node in W [m].
  Eigen::Vector3d Position(NodeId n) const;
  // The valid air node nearest to p_W within `radius_m`, if any.
  std::optional<NodeId> NearestAirNode(const Eigen::Vector3d& p_W, double radius_m) const;
  // Whether the quiet zones allow a piece a-b in mode.
  bool Quiet(formats::Mode mode, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

  // Appends the edges leaving n.
  void Successors(NodeId n, std::vector<LatticeEdge>* out) const;

 private:
  std::array<int, 3> AirIndex(NodeId n) const;
  // An air node on the sub-lattice whose field distance is at least threshold_m.
  bool AirClear(NodeId n, double threshold_m) const;
  // Whether the robot's ball (radius R) swept from one air node to another stays free.
  bool SweptFree(NodeId from, NodeId to) const;
  // Whether grid index `index` on `axis` lies on the air sub-lattice.
  bool OnAirLattice(int axis, int index) const;
  // The lowest air node above wheel node w within max_rise_m, with a free rise.
  std::optional<NodeId> TakeoffNode(maps::SurfaceId w) const;
  void WheelSuccessors(maps::SurfaceId w, std::vector<LatticeEdge>* out) const;
  void AirSuccessors(NodeId n, std::vector<LatticeEdge>* out) const;
  // The swept edges between wide and narrow nodes leaving n (narrow passages on).
  void NarrowSuccessors(NodeId n, bool wide, std::vector<LatticeEdge>* out) const;
  bool RollAllowed(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  void AddEdge(NodeId from, NodeId to, formats::Mode mode, std::vector<LatticeEdge>* out) const;

  const maps::GroundModel& ground_;
  const maps::DistanceField& field_;
  const CostModel& model_;
  std::vector<QuietZone> quiet_;
  LatticeOptions options_;
  double resolution_m_;
  double robot_radius_m_;     // R: capsule radius + half axis
  maps::CollisionChecker sphere_;  // the robot at any yaw: a ball of radius R
  double air_clearance_m_;    // wide node threshold on D
  double narrow_clearance_m_;  // narrow node threshold on D
  std::array<int, 3> air_phase_{};  // grid index mod air_stride of the air sub-lattice
};

enum class SearchStatus { kSolved, kNoPath, kStopped };
const char* ToString(SearchStatus status);

struct SearchProgress {
  std::size_t expanded = 0;
  double lower_bound = 0;   // smallest f = g + h on the open list
};

struct SearchResult {
  SearchStatus status = SearchStatus::kNoPath;
  double cost = 0;                 // objective of the path
  std::vector<NodeId> nodes;       // start .. goal
  std::vector<formats::Mode> edge_modes;  // nodes.size() - 1 modes
  std::size_t expanded = 0;        // nodes taken off the open list
  std::size_t reached = 0;         // nodes given a cost (hash-map entries)
  std::size_t memory_bytes = 0;    // estimate of the search's peak memory
  double time_s = 0;
  std::string Summary() const;
};

struct SearchOptions {
  std::function<void(const SearchProgress&)> progress;  // called every progress_every expansions
  std::size_t progress_every = 200000;
  // Asked every stop_every expansions (often enough that a time limit holds to a few
  // milliseconds of search); true ends the search.
  std::function<bool()> stop;
  std::size_t stop_every = 1000;
};

// A* from start to goal (Dijkstra when use_heuristic is false).
SearchResult ShortestPath(const Lattice& lattice, NodeId start, NodeId goal, bool use_heuristic = true,
                          const SearchOptions& options = {});

}  // namespace capsule::planner
