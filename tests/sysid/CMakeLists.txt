capsule_add_gtest(ulog_test SOURCES ulog_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(ulog_shared_logs_test SOURCES ulog_shared_logs_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(flight_csv_test SOURCES flight_csv_test.cc DEPS capsule::logs LABELS sysid)
capsule_add_gtest(log_series_test SOURCES log_series_test.cc DEPS capsule::logs LABELS sysid)
# Runs the `capsule` executable, so it is built first.
capsule_add_gtest(cmd_log_test SOURCES cmd_log_test.cc
  DEPS nlohmann_json::nlohmann_json capsule::dynamics capsule::logs capsule::robot LABELS sysid)
if(TARGET cmd_log_test)
  add_dependencies(cmd_log_test capsule)
endif()
capsule_add_gtest(aerial_fit_test SOURCES aerial_fit_test.cc DEPS capsule::sysid capsule::dynamics LABELS sysid)
capsule_add_gtest(multirotor_test SOURCES multirotor_test.cc DEPS capsule::sysid capsule::dynamics capsule::logs LABELS sysid)
capsule_add_gtest(simulator_log_test SOURCES simulator_log_test.cc DEPS capsule::sysid capsule::control capsule::logs LABELS sysid)
