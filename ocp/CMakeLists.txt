# capsule::ocp: Ipopt trajectory refinement of plan segments on the dynamics models.
# Uses dynamics, robot and maps (the distance field, the ground model); Ipopt stays
# behind src/ipopt_adapter.cc, Ceres Jets inside src/.
capsule_add_module(ocp
  SOURCES
    src/problem.cc
    src/ipopt_adapter.cc
    src/params.cc
    src/settings.cc
    src/flight.cc
    src/wheel.cc
    src/wheel_contact.cc
    src/ground_obstacles.cc
    src/refine.cc
    src/sampling.cc
    src/knot_profile.cc
  PUBLIC_DEPS capsule::dynamics capsule::formats capsule::robot capsule::maps Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::IPOPT Ceres::ceres nlohmann_json::nlohmann_json)
