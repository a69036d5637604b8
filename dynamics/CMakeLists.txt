# capsule::dynamics: equations of motion in both modes, mixer, rotors, power.
# A leaf: it knows the robot description and nothing of maps, planning or MAVLink.
capsule_add_module(dynamics
  SOURCES src/aerial_model.cc src/battery.cc src/flight_power.cc src/mixer.cc src/power.cc src/rotor.cc src/wheel_model.cc
  PUBLIC_DEPS capsule::robot Eigen3::Eigen)
