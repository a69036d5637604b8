# One folder of tests a module; each folder's CMakeLists.txt declares its executables
# with capsule_add_gtest(). A folder appears once its module has tests.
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
