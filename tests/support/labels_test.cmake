# capsule_add_gtest applies every label it is given, not only the first: the fuzz corpus
# replays carry their module's label and `fuzz`, so `-L fuzz` and each module's label
# both select them, and the two together select only that module's.
# Usage: cmake -DCTEST=... -DBUILD_DIR=... -DWORK_DIR=... -P labels_test.cmake
#
# ctest -N rewrites the build's Testing/Temporary/LastTest.log, the log of the run this
# test is part of: it lists a copy of the build's CTestTestfile.cmake files in WORK_DIR
# instead (they include the discovered tests by absolute path).
file(REMOVE_RECURSE ${WORK_DIR})
file(GLOB_RECURSE testfiles RELATIVE ${BUILD_DIR} ${BUILD_DIR}/CTestTestfile.cmake ${BUILD_DIR}/*/CTestTestfile.cmake)
foreach(f ${testfiles})
  get_filename_component(dir ${f} DIRECTORY)
  file(COPY ${BUILD_DIR}/${f} DESTINATION ${WORK_DIR}/${dir})
endforeach()

function(count_tests out)
  execute_process(COMMAND ${CTEST} --test-dir ${WORK_DIR} -N ${ARGN}
    OUTPUT_VARIABLE text RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR NOT text MATCHES "Total Tests: ([0-9]+)")
    message(FATAL_ERROR "ctest -N ${ARGN} failed (${rc}):\n${text}")
  endif()
  set(${out} ${CMAKE_MATCH_1} PARENT_SCOPE)
endfunction()

set(failed 0)
function(expect what expected)
  count_tests(n ${ARGN})
  if(NOT n EQUAL expected)
    message(SEND_ERROR "${what}: ${n} tests, expected ${expected} (ctest -N ${ARGN})")
  else()
    message(STATUS "${what}: ${n} tests")
  endif()
endfunction()

# robot_file_fuzz_corpus_test: 1 test; formats_{plan,trajectory}_fuzz_corpus_test: 1
# each; firmware_bridge_fuzz_corpus_test: 2.
expect("fuzz" 5 -L "^fuzz$")
expect("robot and fuzz" 1 -L "^robot$" -L "^fuzz$")
expect("formats and fuzz" 2 -L "^formats$" -L "^fuzz$")
expect("firmware_bridge and fuzz" 2 -L "^firmware_bridge$" -L "^fuzz$")
# The first label still applies to all of a module's tests, the fuzz replay among them.
count_tests(robot -L "^robot$")
if(robot LESS 2)
  message(SEND_ERROR "robot: ${robot} tests, expected the reader's tests and the fuzz replay")
endif()
