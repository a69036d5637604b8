# capsule::planner: cost model, plan.json, the exact lattice reference planner, the
# OMPL sampling planner over the hybrid world, the mission layer (endpoints, planner
# choice, shortening) and plan pictures. Uses maps and robot.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLANNER_CAIRO REQUIRED IMPORTED_TARGET cairo)

# OMPL 1.5 (Debian) ships variables only; wrap them in an imported target.
find_package(ompl REQUIRED)
if(NOT TARGET planner_ompl)
  add_library(planner_ompl INTERFACE IMPORTED)
  set_target_properties(planner_ompl PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${OMPL_LIBRARIES}")
endif()

capsule_add_module(planner
  SOURCES
    src/cost_model.cc
    src/plan.cc
    src/lattice.cc
    src/hybrid_world.cc
    src/sampling_planner.cc
    src/mission.cc
    src/plan_picture.cc
  PUBLIC_DEPS capsule::maps capsule::robot Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::PLANNER_CAIRO planner_ompl)
