# The capsule binary's contract on bad input, across commands. Each script takes the
# binary, its inputs and a work folder.
set(capsule_bin $<TARGET_FILE:capsule>)
set(incline_map ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt)
set(incline_plan ${PROJECT_SOURCE_DIR}/tests/ocp/plans/incline_cliff.json)
set(work ${CMAKE_CURRENT_BINARY_DIR})
capsule_add_script_test(apps_cli_bad_numbers SCRIPT run_bad_numbers.sh LABELS apps ARGS ${capsule_bin}
  ${PROJECT_SOURCE_DIR}/tests/firmware_bridge/data/hand_written_trajectory.json ${incline_map} ${work}/bad_numbers)
capsule_add_script_test(apps_cli_bad_plans SCRIPT run_bad_plans.sh LABELS apps TIMEOUT 1200
  ARGS ${capsule_bin} ${incline_plan} ${incline_map} ${work}/bad_plans)
capsule_add_script_test(apps_cli_outputs SCRIPT run_outputs.sh LABELS apps TIMEOUT 1200
  ARGS ${capsule_bin} ${incline_plan} ${incline_map} ${work}/outputs)
capsule_add_script_test(apps_cli_refine_contact SCRIPT run_refine_contact.sh LABELS apps
  ARGS ${capsule_bin} ${incline_plan} ${incline_map} ${work}/refine_contact)
capsule_add_script_test(apps_cli_robot_show SCRIPT run_robot_show.sh LABELS apps TIMEOUT 300
  ARGS ${capsule_bin} ${PROJECT_SOURCE_DIR}/robot/capsulebot.yaml ${work}/robot_show)
capsule_add_script_test(apps_cli_big_inputs SCRIPT run_big_inputs.sh LABELS apps
  ARGS ${capsule_bin} ${work}/big_inputs)
capsule_add_script_test(apps_cli_battery SCRIPT run_battery.sh LABELS apps mission
  ARGS ${capsule_bin} ${incline_map} ${work}/battery)
capsule_add_script_test(apps_cli_excite SCRIPT run_excite.sh LABELS apps ARGS ${capsule_bin}
  ${PROJECT_SOURCE_DIR}/maps/scenarios/wall.bt ${PROJECT_SOURCE_DIR}/robot/examples/quad_f450.yaml ${work}/excite)
