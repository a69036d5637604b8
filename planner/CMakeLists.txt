# capsule::planner: cost model, plan.json, the exact lattice reference planner and the
# mission layer (endpoints, planner choice). Uses maps and robot.
capsule_add_module(planner
  SOURCES
    src/cost_model.cc
    src/plan.cc
    src/lattice.cc
    src/mission.cc
  PUBLIC_DEPS capsule::maps capsule::robot Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
