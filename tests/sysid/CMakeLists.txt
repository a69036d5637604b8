capsule_add_gtests(DEPS capsule::logs LABELS sysid TESTS ulog ulog_shared_logs flight_csv log_series)
# Runs the `capsule` executable, so it is built first.
capsule_add_gtest(cmd_log_test SOURCES cmd_log_test.cc
  DEPS nlohmann_json::nlohmann_json capsule::dynamics capsule::logs capsule::robot LABELS sysid)
if(TARGET cmd_log_test)
  add_dependencies(cmd_log_test capsule)
endif()
capsule_add_gtests(DEPS capsule::sysid capsule::dynamics LABELS sysid TESTS aerial_fit aerial_residual)
capsule_add_gtests(DEPS capsule::sysid capsule::dynamics capsule::logs LABELS sysid TESTS multirotor px4_like_log)
capsule_add_gtests(DEPS capsule::sysid capsule::control capsule::logs LABELS sysid TESTS simulator_log wheel_fit robot_fit)
capsule_add_gtest(excitation_test SOURCES excitation_test.cc DEPS capsule::sysid capsule::control capsule::formats capsule::robot LABELS sysid)
capsule_add_gtest(excitation_fit_test SOURCES excitation_fit_test.cc DEPS capsule::sysid capsule::control capsule::dynamics capsule::logs capsule::robot LABELS sysid)
