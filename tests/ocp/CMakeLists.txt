find_package(Ceres REQUIRED)
capsule_add_gtest(ocp_jacobian_test SOURCES jacobian_test.cc DEPS capsule::ocp LABELS ocp)
capsule_add_gtest(ocp_flight_test SOURCES flight_test.cc DEPS capsule::ocp LABELS ocp)
capsule_add_gtest(ocp_wheel_test SOURCES wheel_test.cc DEPS capsule::ocp LABELS ocp)
capsule_add_gtest(ocp_refine_test SOURCES refine_test.cc DEPS capsule::ocp nlohmann_json::nlohmann_json LABELS ocp)
capsule_add_gtest(ocp_follow_test SOURCES follow_test.cc DEPS capsule::ocp capsule::control capsule::mission capsule::planner LABELS ocp)
capsule_add_gtest(ocp_planner_plans_test SOURCES planner_plans_test.cc DEPS capsule::ocp capsule::planner capsule::maps capsule::robot LABELS ocp)
capsule_add_gtest(ocp_wheel_knots_test SOURCES wheel_knots_test.cc DEPS capsule::ocp capsule::control capsule::mission LABELS ocp)
capsule_add_gtest(ocp_wheel_clearance_test SOURCES wheel_clearance_test.cc DEPS capsule::ocp capsule::planner capsule::maps capsule::robot LABELS ocp)
capsule_add_gtest(ocp_wheel_speed_test SOURCES wheel_speed_test.cc DEPS capsule::ocp capsule::control capsule::mission capsule::planner LABELS ocp)

# capsule refine on the command line: the pictures are written, bad input exits non-zero.
if(CAPSULE_BUILD_TESTS AND TARGET capsule)
  set(ocp_scen ${PROJECT_SOURCE_DIR}/maps/scenarios)
  set(ocp_plans ${CMAKE_CURRENT_SOURCE_DIR}/plans)
  add_test(NAME ocp_cli_refine_png COMMAND capsule refine --plan ${ocp_plans}/incline_cliff.json
    --map ${ocp_scen}/incline_cliff.bt --out ${CMAKE_CURRENT_BINARY_DIR}/cli_traj.json
    --png ${CMAKE_CURRENT_BINARY_DIR}/cli_traj.png)
  set_tests_properties(ocp_cli_refine_png PROPERTIES LABELS ocp
    PASS_REGULAR_EXPRESSION "pictures: .*cli_traj.png \\(over the map\\), .*cli_traj_time.png \\(time plots\\)")
  add_test(NAME ocp_cli_refine_bad_rate COMMAND capsule refine --plan ${ocp_plans}/incline_cliff.json
    --map ${ocp_scen}/incline_cliff.bt --rate 0)
  set_tests_properties(ocp_cli_refine_bad_rate PROPERTIES LABELS ocp
    PASS_REGULAR_EXPRESSION "--rate must be in")
endif()
