find_package(octomap REQUIRED)
capsule_add_gtest(maps_file_test SOURCES map_file_test.cc DEPS capsule::maps octomap octomath LABELS maps)
capsule_add_gtest(maps_ground_test SOURCES ground_model_test.cc DEPS capsule::maps capsule::robot LABELS maps)
capsule_add_gtest(maps_distance_test SOURCES distance_field_test.cc DEPS capsule::maps LABELS maps)

# libFuzzer target for the loading path (clang only): cmake -DCAPSULE_BUILD_FUZZERS=ON
# with CXX=clang++, then build maps_load_fuzzer (docs/maps.md, "Fuzzing").
if(CAPSULE_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(maps_load_fuzzer load_fuzzer.cc)
  target_link_libraries(maps_load_fuzzer PRIVATE capsule::maps)
  target_compile_options(maps_load_fuzzer PRIVATE -fsanitize=fuzzer,address)
  target_link_options(maps_load_fuzzer PRIVATE -fsanitize=fuzzer,address)
endif()
