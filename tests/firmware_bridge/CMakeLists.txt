capsule_add_gtest(firmware_bridge_codec_test
  SOURCES codec_test.cc
  DEPS capsule::firmware_bridge
  LABELS firmware_bridge)
capsule_add_gtest(firmware_bridge_test
  SOURCES bridge_test.cc
  DEPS capsule::firmware_bridge
  LABELS firmware_bridge)
capsule_add_gtest(firmware_bridge_end_to_end_test
  SOURCES end_to_end_test.cc
  DEPS capsule::firmware_bridge capsule::robot Threads::Threads
  LABELS firmware_bridge)
capsule_add_gtest(firmware_bridge_hostile_link_test
  SOURCES hostile_link_test.cc
  DEPS capsule::firmware_bridge capsule::robot
  LABELS firmware_bridge)
capsule_add_gtest(firmware_bridge_fuzz_corpus_test
  SOURCES fuzz_corpus_test.cc fuzz_parser.cc
  DEPS capsule::firmware_bridge
  LABELS firmware_bridge fuzz)

# node-mavlink interoperability (node/interop.js, node/gcs.js), run by a script that
# installs the pinned package (npm ci) and skips, saying why, without node or npm.
if(CAPSULE_BUILD_TESTS)
  add_executable(firmware_bridge_interop_tool interop_tool.cc)
  target_link_libraries(firmware_bridge_interop_tool PRIVATE capsule::firmware_bridge nlohmann_json::nlohmann_json)
  target_compile_options(firmware_bridge_interop_tool PRIVATE -Wall -Wextra)
endif()
capsule_add_script_test(firmware_bridge_node_interop SCRIPT run_interop.sh LABELS firmware_bridge
  TIMEOUT 300 SKIP_RETURN_CODE 77 ARGS $<TARGET_FILE:firmware_bridge_interop_tool> $<TARGET_FILE:capsule>
  ${CMAKE_CURRENT_SOURCE_DIR}/node ${CMAKE_CURRENT_BINARY_DIR}/interop)

# libFuzzer target of the parser: configure with CXX=clang++ -DCAPSULE_BUILD_FUZZERS=ON.
# The codec sources are compiled into it so that they are instrumented too.
if(CAPSULE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(WARNING "CAPSULE_BUILD_FUZZERS needs clang (CXX=clang++); firmware_bridge_fuzz_parser not built")
  else()
    find_package(OpenSSL REQUIRED COMPONENTS Crypto)
    set(fb_src ${PROJECT_SOURCE_DIR}/firmware_bridge/src)
    add_executable(firmware_bridge_fuzz_parser fuzz_parser.cc
      ${fb_src}/message_definition.cc ${fb_src}/messages.cc ${fb_src}/signing.cc ${fb_src}/codec.cc)
    target_include_directories(firmware_bridge_fuzz_parser PRIVATE ${PROJECT_SOURCE_DIR}/firmware_bridge/include)
    target_compile_options(firmware_bridge_fuzz_parser PRIVATE -fsanitize=fuzzer,address,undefined -g)
    target_link_options(firmware_bridge_fuzz_parser PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(firmware_bridge_fuzz_parser PRIVATE OpenSSL::Crypto)
  endif()
endif()
capsule_add_script_test(firmware_bridge_cli SCRIPT run_cli_e2e.sh LABELS firmware_bridge TIMEOUT 300
  ARGS $<TARGET_FILE:capsule> ${CMAKE_CURRENT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/cli
  ${PROJECT_SOURCE_DIR}/maps/scenarios/incline_cliff.bt)
