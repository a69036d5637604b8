# capsule::planner: cost model, plan.json, the exact lattice reference planner, the
# OMPL sampling planner over the hybrid world and its wheel-run optimiser, the mission
# layer (endpoints, planner choice, shortening) and plan pictures. Uses maps, robot and
# dynamics (the flight power model the cost model prices flight with).
capsule_add_module(planner
  SOURCES
    src/cost_model.cc
    src/plan.cc
    src/charge.cc
    src/lattice.cc
    src/hybrid_world.cc
    src/air_pull_down.cc
    src/wheel_refine.cc
    src/sampling_planner.cc
    src/mission.cc
    src/plan_picture.cc
  PUBLIC_DEPS capsule::formats capsule::maps capsule::robot Eigen3::Eigen
  PRIVATE_DEPS capsule::dynamics nlohmann_json::nlohmann_json PkgConfig::CAIRO capsule_deps::ompl)
