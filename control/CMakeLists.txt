# capsule::control: the paper's onboard controllers, the mode manager and the closed-loop
# simulator. Uses dynamics; knows nothing of maps or MAVLink.
capsule_add_module(control
  SOURCES src/aerial_controller.cc src/estimator.cc src/onboard.cc src/params.cc src/scenarios.cc src/simulator.cc
          src/terrain.cc
          src/wheel_balance_design.cc src/wheel_controller.cc src/trajectory_follower.cc
  PUBLIC_DEPS capsule::dynamics capsule::formats capsule::robot)
