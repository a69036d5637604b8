find_package(PkgConfig REQUIRED)
pkg_check_modules(MISSION_TEST_CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
capsule_add_gtest(mission_adapters_test SOURCES sim_adapters_test.cc DEPS capsule::mission LABELS mission)
capsule_add_gtest(mission_report_test SOURCES report_test.cc
  DEPS capsule::mission PkgConfig::MISSION_TEST_CAIRO OpenSSL::Crypto LABELS mission)
# Runs the capsule executable on each shipped scenario (one CTest test each).
capsule_add_gtest(mission_cli_test SOURCES mission_cli_test.cc
  DEPS nlohmann_json::nlohmann_json capsule::planner capsule::formats capsule::robot LABELS mission)
if(TARGET mission_cli_test)
  add_dependencies(mission_cli_test capsule)
endif()
capsule_add_gtest(mission_simulated_vehicle_test SOURCES simulated_vehicle_test.cc DEPS capsule::mission LABELS mission)
# capsule vehicle --map + capsule mission --upload on loopback (the default mission, ~45 s).
capsule_add_script_test(mission_vehicle_upload SCRIPT run_vehicle_mission.sh LABELS mission TIMEOUT 300
  ARGS $<TARGET_FILE:capsule> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/vehicle_upload)
# Roll round a wall or fly over it, where the two cost about the same: plan, refine and
# simulate both; the planner's choice must be the one cheaper in simulation.
capsule_add_gtest(mission_decision_test SOURCES decision_test.cc DEPS capsule::mission LABELS mission)
# A flight blocked by a wall ends its clock short of the end: the closed loop, and
# capsule simulate --trajectory's exit code and message.
capsule_add_gtest(mission_arrival_test SOURCES arrival_test.cc DEPS capsule::mission nlohmann_json::nlohmann_json LABELS mission)
if(TARGET mission_arrival_test)
  add_dependencies(mission_arrival_test capsule)
endif()
