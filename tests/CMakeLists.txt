# One folder of tests a module; each folder's CMakeLists.txt declares its executables
# with capsule_add_gtest() or capsule_add_gtests(), its scripts with
# capsule_add_script_test(). A folder appears once its module has tests.

# capsule_add_gtests([PREFIX p] DEPS ... LABELS ... TESTS a b ...)
# capsule_add_gtest(pa_test SOURCES a_test.cc DEPS ... LABELS ...) for each of TESTS:
# one home for the dependencies and labels a folder's tests share.
function(capsule_add_gtests)
  cmake_parse_arguments(arg "" "PREFIX" "DEPS;LABELS;TESTS" ${ARGN})
  foreach(test ${arg_TESTS})
    capsule_add_gtest(${arg_PREFIX}${test}_test SOURCES ${test}_test.cc DEPS ${arg_DEPS} LABELS ${arg_LABELS})
  endforeach()
endfunction()

# capsule_add_script_test(NAME SCRIPT script LABELS ... [TIMEOUT s] [SKIP_RETURN_CODE n] ARGS ...)
# One CTest test that runs this folder's shell script with ARGS, when tests are built and
# the capsule binary is (the scripts run it). TIMEOUT as capsule_add_gtest's (600 s).
function(capsule_add_script_test name)
  cmake_parse_arguments(arg "" "SCRIPT;TIMEOUT;SKIP_RETURN_CODE" "LABELS;ARGS" ${ARGN})
  if(NOT CAPSULE_BUILD_TESTS OR NOT TARGET capsule)
    return()
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 600)
  endif()
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${arg_SCRIPT} ${arg_ARGS})
  set_tests_properties(${name} PROPERTIES LABELS "${arg_LABELS}" TIMEOUT ${arg_TIMEOUT})
  if(DEFINED arg_SKIP_RETURN_CODE)
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE ${arg_SKIP_RETURN_CODE})
  endif()
endfunction()

foreach(module formats robot dynamics control report maps planner ocp sysid firmware_bridge apps mission)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
# Every label given to capsule_add_gtest reaches its tests (the fuzz corpus replays'
# labels); label packaging, with the other checks of the build itself.
if(CAPSULE_BUILD_TESTS)
  add_test(NAME gtest_labels
    COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/labels_work -P ${CMAKE_CURRENT_SOURCE_DIR}/support/labels_test.cmake)
  set_tests_properties(gtest_labels PROPERTIES LABELS packaging TIMEOUT 60)
endif()
# The installed package and a project built against it (label packaging).
add_subdirectory(packaging)
# The MuJoCo referee (capsule's models against an independent physics engine), when
# CapsuleDependencies found MuJoCo.
if(capsule_mujoco_referee)
  add_subdirectory(referee)
endif()
