find_package(Catch2 2.13 REQUIRED)
include(Catch)

# rotkit_add_tests(<executable> SOURCES ... LIBRARIES ...): one Catch2 main per
# executable, CTest registration through catch_discover_tests.
function(rotkit_add_tests name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;PROPERTIES" ${ARGN})
  add_executable(${name} support/catch_main.cpp ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${ARG_LIBRARIES})
  rotkit_project_target(${name})
  catch_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES ${ARG_PROPERTIES})
endfunction()

rotkit_add_tests(rotkit_core_tests
  SOURCES
    test_errors.cpp
    test_tolerances.cpp
    test_matchers.cpp
    test_representations.cpp
    test_rotation.cpp
    test_compose.cpp
  LIBRARIES rotkit::rotkit)
