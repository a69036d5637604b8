# capsule::planner: cost model, plan.json, the exact lattice reference planner, the
# mission layer (endpoints, planner choice) and plan pictures. Uses maps and robot.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLANNER_CAIRO REQUIRED IMPORTED_TARGET cairo)

capsule_add_module(planner
  SOURCES
    src/cost_model.cc
    src/plan.cc
    src/lattice.cc
    src/mission.cc
    src/plan_picture.cc
  PUBLIC_DEPS capsule::maps capsule::robot Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::PLANNER_CAIRO)
