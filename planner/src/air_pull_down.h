// Pulling an air segment's corners onto the clearance the flight keeps (private to
// planner/).
#pragma once

#include <Eigen/Core>

#include <vector>

#include "capsule/planner/hybrid_world.h"

namespace capsule::planner {

// Moves the interior waypoints of the air segment w (its ends stay: the take-off's top
// and the landing's start) while a move lowers the segment's objective and both pieces
// at the moved waypoint keep HybridWorld::FlightFree (clearance R and the quiet zones).
//
// The search's air nodes keep the lattice's wide clearance (R plus the sphere-tracing
// margin of the sub-lattice, lattice.h), and a shortcut between them ends at such a
// node, so a path over an obstacle passes higher than its pieces need; the optimizer's
// flight keeps only its distance constraint (ocp::OcpParams::clearance_m, the same
// R = footprint radius + maps.clearance_margin_m). Lowering the corners prices the climb
// and the descent the robot flies.
//
// A pattern search: each interior waypoint tries the six axis steps of length s, keeps
// the first that lowers the objective of its two pieces and is free; s halves from
// kFirstStepM to kLastStepM once no waypoint moves. Every accepted move keeps the
// segment valid and lowers its objective.
void PullDownAir(const HybridWorld& world, std::vector<Eigen::Vector3d>* w);

}  // namespace capsule::planner
