# capsule_add_module(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library a module: target capsule_NAME, alias capsule::NAME, headers under
# NAME/include/capsule/NAME/. It is installed with its headers and exported as
# capsule::NAME in capsuleTargets (cmake/CapsulePackage.cmake), so a new module is in
# the package without more lines; its third-party dependencies go in
# cmake/CapsuleLibraryDependencies.cmake, which the installed config finds again.
function(capsule_add_module name)
  cmake_parse_arguments(arg "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(capsule_${name} ${arg_SOURCES})
  add_library(capsule::${name} ALIAS capsule_${name})
  target_include_directories(capsule_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(capsule_${name} PUBLIC ${arg_PUBLIC_DEPS} PRIVATE ${arg_PRIVATE_DEPS})
  target_compile_features(capsule_${name} PUBLIC cxx_std_17)
  target_compile_options(capsule_${name} PRIVATE -Wall -Wextra)
  set_target_properties(capsule_${name} PROPERTIES OUTPUT_NAME capsule_${name} EXPORT_NAME ${name})
  install(TARGETS capsule_${name} EXPORT capsuleTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # Two modules may share one folder's include/ (logs and sysid): install it once.
  get_property(headers_installed DIRECTORY PROPERTY capsule_headers_installed)
  if(NOT headers_installed AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
      FILES_MATCHING PATTERN "*.h")
    set_property(DIRECTORY PROPERTY capsule_headers_installed TRUE)
  endif()
endfunction()

# capsule_add_gtest(NAME SOURCES ... DEPS ... [LABELS ...])
# One GoogleTest executable; every TEST in it becomes a CTest test.
# CAPSULE_SOURCE_DIR and CAPSULE_SHARED_DATA reach the tests through the environment.
function(capsule_add_gtest name)
  cmake_parse_arguments(arg "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT CAPSULE_BUILD_TESTS)
    return()
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 600)
  endif()
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support/
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_compile_definitions(${name} PRIVATE
    CAPSULE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CAPSULE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${arg_TIMEOUT})
  # gtest_discover_tests hands its PROPERTIES on as one flat list, so LABELS a b would
  # set only a: the labels are set from a file CTest includes after the discovered
  # tests (${name}_TESTS lists them).
  if(arg_LABELS)
    set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
    file(WRITE ${labels_file}
      "if(${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS [==[${arg_LABELS}]==])\nendif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
  endif()
endfunction()
