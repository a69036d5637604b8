find_package(octomap REQUIRED)
capsule_add_gtest(maps_file_test SOURCES map_file_test.cc DEPS capsule::maps octomap octomath LABELS maps)
capsule_add_gtest(maps_ground_test SOURCES ground_model_test.cc DEPS capsule::maps capsule::robot LABELS maps)
capsule_add_gtest(maps_distance_test SOURCES distance_field_test.cc DEPS capsule::maps LABELS maps)
capsule_add_gtest(maps_scenario_test SOURCES scenario_test.cc DEPS capsule::maps LABELS maps)
capsule_add_gtest(maps_conditioned_cells_test SOURCES conditioned_cells_test.cc DEPS capsule::maps capsule::robot LABELS maps)

# The command line on the shipped maps (apps/cmd_map.cc).
if(CAPSULE_BUILD_TESTS AND TARGET capsule)
  add_test(NAME maps_cli_info COMMAND capsule map info ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt --json)
  set_tests_properties(maps_cli_info PROPERTIES LABELS maps
    PASS_REGULAR_EXPRESSION "\"resolution_m\": 0.05")
  add_test(NAME maps_cli_render COMMAND capsule map render ${PROJECT_SOURCE_DIR}/maps/scenarios/building.bt
    --below 3.4 --out ${CMAKE_CURRENT_BINARY_DIR}/building_floor1.png)
  set_tests_properties(maps_cli_render PROPERTIES LABELS maps)
  add_test(NAME maps_cli_mapgen COMMAND capsule mapgen wall --resolution 0.2 --out ${CMAKE_CURRENT_BINARY_DIR}/wall_02.bt)
  set_tests_properties(maps_cli_mapgen PROPERTIES LABELS maps)
  add_test(NAME maps_cli_bad_file COMMAND capsule map info ${PROJECT_SOURCE_DIR}/maps/CMakeLists.txt)
  set_tests_properties(maps_cli_bad_file PROPERTIES LABELS maps
    PASS_REGULAR_EXPRESSION "not an OctoMap file")
  # A lidar run 4 m west of the wall map's wall: the written map has observed free space
  # and no floor, so conditioning infers one when the result is read back.
  add_test(NAME maps_cli_scan COMMAND capsule map scan ${PROJECT_SOURCE_DIR}/maps/scenarios/wall.bt
    --sensor lidar2d --path "10,2 10,12" --spacing 1 --out ${CMAKE_CURRENT_BINARY_DIR}/wall_scan.bt)
  set_tests_properties(maps_cli_scan PROPERTIES LABELS maps PASS_REGULAR_EXPRESSION "wrote .*wall_scan.bt")
  add_test(NAME maps_cli_scan_info COMMAND capsule map info ${CMAKE_CURRENT_BINARY_DIR}/wall_scan.bt)
  set_tests_properties(maps_cli_scan_info PROPERTIES LABELS maps DEPENDS maps_cli_scan
    PASS_REGULAR_EXPRESSION "inferred floors under [1-9][0-9]* columns")
  add_test(NAME maps_cli_scan_bad_sensor COMMAND capsule map scan ${PROJECT_SOURCE_DIR}/maps/scenarios/wall.bt
    --sensor sonar --path "2,2 2,12" --out ${CMAKE_CURRENT_BINARY_DIR}/never.bt)
  set_tests_properties(maps_cli_scan_bad_sensor PROPERTIES LABELS maps
    PASS_REGULAR_EXPRESSION "unknown sensor 'sonar' \\(known: lidar2d, depth, points\\)")
endif()

# libFuzzer target of the loading path: configure with CXX=clang++ -DCAPSULE_BUILD_FUZZERS=ON,
# build maps_load_fuzzer, run it on tests/maps/fuzz_corpus/ (docs/maps.md, "Fuzzing").
# The loader's sources are compiled into it so that they carry the coverage
# instrumentation and the sanitizers.
if(CAPSULE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(WARNING "CAPSULE_BUILD_FUZZERS needs clang (CXX=clang++); maps_load_fuzzer not built")
  else()
    add_executable(maps_load_fuzzer load_fuzzer.cc
      ${PROJECT_SOURCE_DIR}/maps/src/map_file.cc ${PROJECT_SOURCE_DIR}/maps/src/voxel_grid.cc)
    target_include_directories(maps_load_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/maps/include)
    target_compile_options(maps_load_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
    target_link_options(maps_load_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(maps_load_fuzzer PRIVATE octomap octomath)
  endif()
endif()
