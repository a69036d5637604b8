# capsule::sysid (see README, "Architecture").
# capsule::logs: the log readers (PX4 ULog, flight-log CSV) and the unified, time-aligned
# view of a log. It has no Ceres, so `capsule log` and the fuzzer stay light.
capsule_add_module(logs
  SOURCES
    src/ulog.cc
    src/log_series.cc
    src/flight_csv.cc
    src/csv_column_map.cc
    src/px4_log_series.cc
  PUBLIC_DEPS
    capsule::formats
    capsule::robot
    Eigen3::Eigen
  PRIVATE_DEPS
    yaml-cpp::yaml-cpp
)

# libFuzzer target for the ULog parser (clang only): cmake -DCAPSULE_BUILD_FUZZERS=ON
# -DCMAKE_CXX_COMPILER=clang++; run with the corpus in tests/sysid/fuzz_corpus/.
if(CAPSULE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CAPSULE_BUILD_FUZZERS needs clang (libFuzzer): set CMAKE_CXX_COMPILER=clang++")
  endif()
  add_executable(ulog_fuzzer fuzz/ulog_fuzzer.cc src/ulog.cc)
  # ulog.h includes formats/input_error.h (header only).
  target_include_directories(ulog_fuzzer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/formats/include)
  target_compile_options(ulog_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
  target_link_options(ulog_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# capsule::sysid: parameter identification with Ceres on the aerial model.
capsule_add_module(sysid
  SOURCES
    src/aerial_fit.cc
    src/aerial_residual.cc
    src/flight_phases.cc
    src/multirotor.cc
    src/wheel_fit.cc
    src/servo_fit.cc
    src/excitation.cc
    src/robot_fit.cc
  PUBLIC_DEPS
    capsule::logs
    capsule::robot
  PRIVATE_DEPS
    capsule::dynamics
    Ceres::ceres
)
