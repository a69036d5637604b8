# The capsule binary's contract on bad input, across commands.
if(CAPSULE_BUILD_TESTS AND TARGET capsule)
  add_test(NAME apps_cli_bad_numbers
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_bad_numbers.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/tests/firmware_bridge/data/hand_written_trajectory.json
      ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt ${CMAKE_CURRENT_BINARY_DIR}/bad_numbers)
  set_tests_properties(apps_cli_bad_numbers PROPERTIES LABELS apps TIMEOUT 600)
  add_test(NAME apps_cli_bad_plans
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_bad_plans.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/tests/ocp/plans/incline_cliff.json
      ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt ${CMAKE_CURRENT_BINARY_DIR}/bad_plans)
  set_tests_properties(apps_cli_bad_plans PROPERTIES LABELS apps TIMEOUT 1200)
  add_test(NAME apps_cli_outputs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_outputs.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/tests/ocp/plans/incline_cliff.json
      ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt ${CMAKE_CURRENT_BINARY_DIR}/outputs)
  set_tests_properties(apps_cli_outputs PROPERTIES LABELS apps TIMEOUT 1200)
  add_test(NAME apps_cli_refine_contact
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_refine_contact.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/tests/ocp/plans/incline_cliff.json
      ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt ${CMAKE_CURRENT_BINARY_DIR}/refine_contact)
  set_tests_properties(apps_cli_refine_contact PROPERTIES LABELS apps TIMEOUT 600)
  add_test(NAME apps_cli_robot_show
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_robot_show.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/robot/capsulebot.yaml ${CMAKE_CURRENT_BINARY_DIR}/robot_show)
  set_tests_properties(apps_cli_robot_show PROPERTIES LABELS apps TIMEOUT 300)
  add_test(NAME apps_cli_big_inputs
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_big_inputs.sh $<TARGET_FILE:capsule> ${CMAKE_CURRENT_BINARY_DIR}/big_inputs)
  set_tests_properties(apps_cli_big_inputs PROPERTIES LABELS apps TIMEOUT 600)
  add_test(NAME apps_cli_battery
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_battery.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt ${CMAKE_CURRENT_BINARY_DIR}/battery)
  set_tests_properties(apps_cli_battery PROPERTIES LABELS "apps;mission" TIMEOUT 600)
  add_test(NAME apps_cli_excite
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_excite.sh $<TARGET_FILE:capsule>
      ${PROJECT_SOURCE_DIR}/maps/scenarios/wall.bt ${PROJECT_SOURCE_DIR}/robot/examples/quad_f450.yaml
      ${CMAKE_CURRENT_BINARY_DIR}/excite)
  set_tests_properties(apps_cli_excite PROPERTIES LABELS apps TIMEOUT 600)
endif()
