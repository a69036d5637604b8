# capsule::maps: OctoMap loading, ground model, distance field, collision, scenario
# maps and map pictures. A leaf: it knows OctoMap, not dynamics or planning.
capsule_add_module(maps
  SOURCES
    src/voxel_grid.cc
    src/map_file.cc
    src/ground_rules.cc
    src/ground_model.cc
    src/distance_field.cc
    src/conditioning.cc
    src/map_transform.cc
    src/floor_inference.cc
    src/hole_closing.cc
    src/map_models.cc
    src/collision.cc
    src/scenarios.cc
    src/render.cc
    src/png_output.cc
    src/sensor_scan.cc
  PUBLIC_DEPS capsule::formats capsule::robot Eigen3::Eigen
  PRIVATE_DEPS octomap octomath PkgConfig::CAIRO)
