# The `capsule` executable: thin command wiring only; algorithms live in the modules.
# Each cmd_*.cc registers its subcommands itself (command.h), so a new command is one
# more line here.
add_executable(capsule
  capsule_main.cc
  command.cc
  cmd_robot.cc
  cmd_bridge.cc
  cmd_simulate.cc
  cmd_mission.cc
  cmd_log.cc
  cmd_map.cc
  cmd_refine.cc
  cmd_plan.cc
  cmd_excite.cc
)
target_link_libraries(capsule PRIVATE
  capsule::robot
  capsule::firmware_bridge
  capsule::control
  capsule::report
  capsule::sysid
  capsule::maps
  capsule::ocp
  capsule::planner
  capsule::mission
  CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(capsule PRIVATE -Wall -Wextra)
# build/capsule, so that the README's commands need no deeper path.
set_target_properties(capsule PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Installed in CMAKE_INSTALL_BINDIR; `capsule mission` finds the shipped default map in
# the installed data folder through its path from there (relocatable with the prefix).
file(RELATIVE_PATH capsule_data_from_bindir ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/capsule)
set_property(SOURCE cmd_mission.cc APPEND PROPERTY COMPILE_DEFINITIONS
  CAPSULE_DATA_FROM_BINDIR="${capsule_data_from_bindir}")
install(TARGETS capsule RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
