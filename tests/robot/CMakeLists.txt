capsule_add_gtest(robot_file_test SOURCES robot_file_test.cc DEPS capsule::robot LABELS robot)

# The robot-file reader's fuzz target: its minimised corpus (fuzz/corpus/) replayed in
# every build, and a libFuzzer build with CXX=clang++ -DCAPSULE_BUILD_FUZZERS=ON
# (docs/building.md, "Fuzzing and sanitizers"), the robot sources compiled in.
capsule_add_gtest(robot_file_fuzz_corpus_test
  SOURCES ${PROJECT_SOURCE_DIR}/tests/support/fuzz_corpus_replay.cc fuzz/robot_file_fuzzer.cc
  DEPS capsule::robot LABELS robot fuzz)
if(TARGET robot_file_fuzz_corpus_test)
  target_compile_definitions(robot_file_fuzz_corpus_test PRIVATE CAPSULE_FUZZ_CORPUS="tests/robot/fuzz/corpus"
    CAPSULE_FUZZ_SUITE=RobotFileFuzzCorpus)
endif()
if(CAPSULE_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(robot_file_fuzzer fuzz/robot_file_fuzzer.cc ${PROJECT_SOURCE_DIR}/robot/src/robot_file.cc
    ${PROJECT_SOURCE_DIR}/formats/src/file_text.cc
    ${PROJECT_BINARY_DIR}/robot/default_robot.cc)
  target_include_directories(robot_file_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/robot/include
    ${PROJECT_SOURCE_DIR}/formats/include)
  target_compile_options(robot_file_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
  target_link_options(robot_file_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(robot_file_fuzzer PRIVATE yaml-cpp::yaml-cpp Eigen3::Eigen)
endif()
