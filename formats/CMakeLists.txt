# capsule::formats: the values every module hands to another (the locomotion mode; the
# plan, trajectory and setpoint types and the one reader and writer of their files). A
# leaf: it knows no algorithm and no other capsule module.
capsule_add_module(formats
  SOURCES
    src/arrival.cc
    src/file_text.cc
    src/mode.cc
    src/output_file.cc
    src/plan.cc
    src/setpoint_clock.cc
    src/trajectory.cc
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
