capsule_add_gtest(planner_cost_test SOURCES cost_model_test.cc DEPS capsule::planner capsule::dynamics capsule::robot LABELS planner)
capsule_add_gtest(planner_charge_test SOURCES charge_test.cc DEPS capsule::planner capsule::dynamics capsule::robot LABELS planner)
capsule_add_gtest(planner_fitted_robot_test SOURCES fitted_robot_test.cc DEPS capsule::planner capsule::maps capsule::robot LABELS planner)
capsule_add_gtest(planner_plan_file_test SOURCES plan_file_test.cc DEPS capsule::planner capsule::robot LABELS planner)
capsule_add_gtests(PREFIX planner_ DEPS capsule::planner capsule::maps capsule::robot LABELS planner
  TESTS lattice hybrid_world sampling scenario)
capsule_add_gtest(planner_mission_test SOURCES mission_test.cc DEPS capsule::planner capsule::maps capsule::ocp capsule::robot
  LABELS planner)

# The command line on the shipped maps (apps/cmd_plan.cc): exit codes 0, 2 and 3.
if(CAPSULE_BUILD_TESTS AND TARGET capsule)
  set(scen ${PROJECT_SOURCE_DIR}/maps/scenarios)
  add_test(NAME planner_cli_incline COMMAND capsule plan --map ${scen}/incline_cliff.bt --start 1,2 --goal 15,2
    --json --out ${CMAKE_CURRENT_BINARY_DIR}/incline_plan.json)
  set_tests_properties(planner_cli_incline PROPERTIES LABELS planner
    PASS_REGULAR_EXPRESSION "\"status\": \"solved\"")
  add_test(NAME planner_cli_outside COMMAND capsule plan --map ${scen}/incline_cliff.bt --start 40,2 --goal 15,2)
  set_tests_properties(planner_cli_outside PROPERTIES LABELS planner WILL_FAIL ON)
  add_test(NAME planner_cli_outside_message COMMAND capsule plan --map ${scen}/incline_cliff.bt --start 40,2 --goal 15,2)
  set_tests_properties(planner_cli_outside_message PROPERTIES LABELS planner
    PASS_REGULAR_EXPRESSION "start \\(40, 2\\) is outside the map")
  add_test(NAME planner_cli_no_path COMMAND capsule plan --map ${scen}/incline_cliff.bt --start 1,2 --goal 15,2
    --quiet 11,2,1,60)
  set_tests_properties(planner_cli_no_path PROPERTIES LABELS planner
    PASS_REGULAR_EXPRESSION "no path from start to goal")
  add_test(NAME planner_cli_bad_flag COMMAND capsule plan --map ${scen}/incline_cliff.bt --start 1,x --goal 15,2)
  set_tests_properties(planner_cli_bad_flag PROPERTIES LABELS planner
    PASS_REGULAR_EXPRESSION "--start '1,x': 'x' is not a number")
  add_test(NAME planner_cli_time_limit COMMAND capsule plan --map ${scen}/hills_50.bt --start 5,5 --goal 45,45
    --planner lattice --time-limit 0.2)
  set_tests_properties(planner_cli_time_limit PROPERTIES LABELS planner
    PASS_REGULAR_EXPRESSION "hit the time limit")
  # One time limit covers the mission and the pure-flight comparison; --json says how
  # long each took.
  add_test(NAME planner_cli_time_split COMMAND capsule plan --map ${scen}/incline_cliff.bt --start 1,2 --goal 15,2
    --time-limit 0.5 --json)
  set_tests_properties(planner_cli_time_split PROPERTIES LABELS planner
    PASS_REGULAR_EXPRESSION "\"pure_flight_time_s\": [0-9]")
  add_test(NAME planner_cli_png COMMAND capsule plan --map ${scen}/wall.bt --start 5,2 --goal 25,2
    --png ${CMAKE_CURRENT_BINARY_DIR}/wall_plan.png)
  set_tests_properties(planner_cli_png PROPERTIES LABELS planner)
endif()

# Real-style maps: every scenario scanned by a simulated lidar and depth camera, planned
# on against the original; every planner's time limit on both (tests/support/real_maps.h).
# Each scenario's scan takes up to about 30 s of CPU and its planners 10 s more; the
# timeout leaves room for a machine shared with other builds.
capsule_add_gtest(planner_real_maps_test SOURCES real_maps_test.cc DEPS capsule::planner capsule::maps capsule::robot
  LABELS planner TIMEOUT 1500)
