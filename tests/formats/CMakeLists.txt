capsule_add_gtest(mode_test SOURCES mode_test.cc enum_names_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_trajectory_test SOURCES trajectory_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_setpoint_clock_test SOURCES setpoint_clock_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_output_file_test SOURCES output_file_test.cc DEPS capsule::formats LABELS formats)
capsule_add_gtest(formats_file_size_test SOURCES file_size_test.cc DEPS capsule::formats LABELS formats)

# The plan.json and trajectory.json readers' fuzz targets: their minimised corpora
# (fuzz/plan_corpus/, fuzz/trajectory_corpus/) replayed in every build, and libFuzzer
# builds with CXX=clang++ -DCAPSULE_BUILD_FUZZERS=ON (docs/building.md, "Fuzzing and
# sanitizers"), the formats sources compiled in for the coverage instrumentation.
foreach(reader plan trajectory)
  if(reader STREQUAL "plan")
    set(suite PlanFileFuzzCorpus)
  else()
    set(suite TrajectoryFileFuzzCorpus)
  endif()
  capsule_add_gtest(formats_${reader}_fuzz_corpus_test
    SOURCES ${PROJECT_SOURCE_DIR}/tests/support/fuzz_corpus_replay.cc fuzz/${reader}_fuzzer.cc
    DEPS capsule::formats LABELS formats fuzz)
  if(TARGET formats_${reader}_fuzz_corpus_test)
    target_compile_definitions(formats_${reader}_fuzz_corpus_test PRIVATE
      CAPSULE_FUZZ_CORPUS="tests/formats/fuzz/${reader}_corpus" CAPSULE_FUZZ_SUITE=${suite})
  endif()
  if(CAPSULE_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    file(GLOB formats_sources ${PROJECT_SOURCE_DIR}/formats/src/*.cc)
    add_executable(formats_${reader}_fuzzer fuzz/${reader}_fuzzer.cc ${formats_sources})
    target_include_directories(formats_${reader}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/formats/include)
    target_compile_options(formats_${reader}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
    target_link_options(formats_${reader}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(formats_${reader}_fuzzer PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  endif()
endforeach()
