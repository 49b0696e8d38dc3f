find_package(Catch2 2.13 REQUIRED)
include(Catch)

option(ROTKIT_BUILD_HEADER_TESTS "Compile each public header on its own (a test of the build)" ON)

# Catch2's main, compiled once (it is the heaviest TU of all) and linked into
# every test executable.
add_library(rotkit_catch_main OBJECT support/catch_main.cpp)
target_include_directories(rotkit_catch_main PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rotkit_catch_main PUBLIC Catch2::Catch2)
rotkit_project_target(rotkit_catch_main)
# The runner needs no optimisation: at -O0 it compiles in half the time of
# -O3 with GCC and a third of clang's -O2 under the sanitizers.
set_source_files_properties(support/catch_main.cpp PROPERTIES COMPILE_OPTIONS -O0)

# rotkit_add_tests(<executable> SOURCES ... LIBRARIES ... [BATCH n]): one Catch2 main per
# executable, CTest registration through catch_discover_tests. Each CTest
# entry runs its test case by name; --warn NoTests makes an entry whose name
# matches no test case fail instead of passing with nothing run (a ';' in a
# test case's name splits it into two such entries: CMake's list separator).
#
# The files of one executable compile in batches (a unity build, as many
# files per batch as BATCH): each batch parses Catch2 and Eigen and
# instantiates the templates its files share (Rotation, the 3×3 products,
# Catch2's) once instead of once per file: GCC took 300 s for the twelve
# core test files one by one, 141 s in two batches (all three executables:
# 633 s, 364 s). Off
# (-DROTKIT_UNITY_TESTS=OFF) when a change to one test file should rebuild
# that file alone.
option(ROTKIT_UNITY_TESTS "Compile each test executable's files in batches (unity build)" ON)
function(rotkit_add_tests name)
  cmake_parse_arguments(ARG "" "BATCH" "SOURCES;LIBRARIES;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  if(ROTKIT_UNITY_TESTS AND ARG_BATCH)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${ARG_BATCH})
  endif()
  target_link_libraries(${name} PRIVATE rotkit_catch_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE Catch2::Catch2 rotkit_synthetic ${ARG_LIBRARIES})
  rotkit_project_target(${name})
  catch_discover_tests(${name} TEST_PREFIX "${name}: " EXTRA_ARGS --warn NoTests PROPERTIES ${ARG_PROPERTIES})
endfunction()

rotkit_add_tests(rotkit_core_tests
  SOURCES
    test_errors.cpp
    test_tolerances.cpp
    test_matchers.cpp
    test_representations.cpp
    test_rotation.cpp
    test_compose.cpp
    test_groups.cpp
    test_orthonormalize.cpp
    test_means.cpp
    test_alignment.cpp
    test_absolute_orientation.cpp
    test_symmetric_eigen.cpp
  LIBRARIES rotkit::rotkit
  BATCH 6)

rotkit_add_tests(rotkit_legoland_tests
  SOURCES
    legoland/test_camera.cpp
    legoland/test_noise_model.cpp
    legoland/test_vanishing_points.cpp
    legoland/test_refinement.cpp
    legoland/test_grouping.cpp
    legoland/test_false_alarms.cpp
    legoland/test_accumulator.cpp
    legoland/test_sphere_clustering.cpp
    legoland/test_self_calibration.cpp
    legoland/test_camera_estimate.cpp
    legoland/test_atlanta.cpp
    legoland/test_segments_file.cpp
    legoland/test_float.cpp
    legoland/test_search.cpp
    legoland/test_upright.cpp
    legoland/test_distortion.cpp
    legoland/test_tracker.cpp
  LIBRARIES ${ROTKIT_LEGOLAND_LINK}
  BATCH 8)

# --- the synthetic protocols of the README, on the seeded scenes of synthetic/ --
# (a program of the tests, not an example: it runs their protocols)
find_package(CLI11 QUIET)
if(ROTKIT_BUILD_YUD_EVAL AND TARGET CLI11::CLI11)
  add_executable(rotkit-protocols protocols/rotkit_protocols.cpp)
  target_link_libraries(rotkit-protocols PRIVATE rotkit_synthetic ${ROTKIT_LEGOLAND_LINK} CLI11::CLI11)
  target_include_directories(rotkit-protocols PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  rotkit_project_target(rotkit-protocols)
endif()

# --- OpenCV: detection and overlays; the command line as users run it -------
if(ROTKIT_HAVE_OPENCV)
  set(opencv_test_sources legoland/test_opencv.cpp legoland/test_calibration.cpp legoland/test_line_refit.cpp
                           legoland/test_segment_joining.cpp
                           legoland/test_demo_scene.cpp legoland/test_tracker_rendered.cpp)
  set(opencv_test_libraries rotkit::opencv ${ROTKIT_LEGOLAND_LINK})
  if(ROTKIT_HAVE_IMAGE_RECORD)
    list(APPEND opencv_test_sources legoland/test_exif.cpp legoland/test_image_record.cpp)
    list(APPEND opencv_test_libraries rotkit::image_record)
  endif()
  if(TARGET rotkit-legoland)
    list(APPEND opencv_test_sources cli/test_cli.cpp)
    list(APPEND opencv_test_libraries opencv_videoio)  # the CLI's test writes a video
  endif()
  rotkit_add_tests(rotkit_opencv_tests SOURCES ${opencv_test_sources} LIBRARIES ${opencv_test_libraries}
    BATCH 4 PROPERTIES TIMEOUT 300)
  if(TARGET rotkit-legoland)
    target_compile_definitions(rotkit_opencv_tests PRIVATE
      "ROTKIT_LEGOLAND_EXE=\"$<TARGET_FILE:rotkit-legoland>\""
      "ROTKIT_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\""
      "ROTKIT_CLI_SCRATCH=\"${CMAKE_CURRENT_BINARY_DIR}/cli_scratch\"")
    add_dependencies(rotkit_opencv_tests rotkit-legoland)
  endif()
endif()

# --- the README's C++ example of the core compiles and runs as written ----------
# Its first ```cpp block, after definitions of the direction matrices it
# uses (x, y, weights), at namespace scope, with a main that returns 0.
file(READ "${PROJECT_SOURCE_DIR}/README.md" readme_text)
string(FIND "${readme_text}" "```cpp\n#include <rotkit/rotkit.hpp>" readme_snippet_start)
if(readme_snippet_start EQUAL -1)
  message(FATAL_ERROR "README.md has no ```cpp block starting with #include <rotkit/rotkit.hpp>")
endif()
math(EXPR readme_snippet_start "${readme_snippet_start} + 7")
string(SUBSTRING "${readme_text}" ${readme_snippet_start} -1 readme_rest)
string(FIND "${readme_rest}" "```" readme_snippet_length)
string(SUBSTRING "${readme_rest}" 0 ${readme_snippet_length} readme_snippet)
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/readme_core_example.cpp" CONTENT
"// Generated from README.md's first C++ example (tests/CMakeLists.txt).
#include <Eigen/Core>
static const Eigen::Matrix3Xd x = Eigen::Matrix3d::Identity();
static const Eigen::Matrix3Xd y = Eigen::Matrix3d::Identity();
static const Eigen::VectorXd weights = Eigen::VectorXd::Ones(3);
@readme_snippet@
int main() { return fit.rms < 1e-12 && both.angle() > 0 ? 0 : 1; }
" @ONLY)
add_executable(rotkit_readme_core_example "${CMAKE_CURRENT_BINARY_DIR}/readme_core_example.cpp")
target_link_libraries(rotkit_readme_core_example PRIVATE rotkit::rotkit)
set_source_files_properties("${CMAKE_CURRENT_BINARY_DIR}/readme_core_example.cpp" PROPERTIES
  COMPILE_OPTIONS "-O0;-Wno-unused-variable")
add_test(NAME "README: the core's C++ example compiles and runs" COMMAND rotkit_readme_core_example)

# --- every public header stands alone -----------------------------------------
# One executable per public header: headers/alone/<name>.cpp includes only
# that header and calls into it. Separate executables, because a template a
# header uses but does not define (Eigen's cross without <Eigen/Geometry>)
# links as long as any object file of the executable instantiates it. Built
# at -O0: they test the build, not speed.
if(ROTKIT_BUILD_HEADER_TESTS)
  file(GLOB_RECURSE ROTKIT_PUBLIC_HEADERS RELATIVE "${PROJECT_SOURCE_DIR}/include"
    CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/include/rotkit/*.hpp")
  file(GLOB alone_sources RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/headers/alone"
    CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/headers/alone/*.cpp")
  add_library(rotkit_header_alone_test OBJECT headers/alone_test.cpp)
  target_include_directories(rotkit_header_alone_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(rotkit_header_alone_test PUBLIC Catch2::Catch2)
  rotkit_project_target(rotkit_header_alone_test)
  set(expected_sources)
  foreach(header IN LISTS ROTKIT_PUBLIC_HEADERS)
    if(header MATCHES "/detail/")
      continue()  # internals need not stand alone for users
    endif()
    string(REGEX REPLACE "^rotkit/(.*)\\.hpp$" "\\1" stem "${header}")
    string(REPLACE "/" "_" stem "${stem}")
    list(APPEND expected_sources "${stem}.cpp")
    if(NOT EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/headers/alone/${stem}.cpp")
      message(FATAL_ERROR "public header ${header} has no test of its own: add tests/headers/alone/${stem}.cpp")
    endif()
    set(libraries ${ROTKIT_LEGOLAND_LINK})
    if(header STREQUAL "rotkit/legoland/opencv.hpp" OR header STREQUAL "rotkit/legoland/demo_scene.hpp")
      if(NOT ROTKIT_HAVE_OPENCV)
        continue()
      endif()
      set(libraries rotkit::opencv ${ROTKIT_LEGOLAND_LINK})
    elseif(header STREQUAL "rotkit/legoland/exif.hpp")
      if(NOT TARGET rotkit::exif)
        continue()
      endif()
      set(libraries rotkit::exif ${ROTKIT_LEGOLAND_LINK})
    elseif(header STREQUAL "rotkit/legoland/image_record.hpp")
      if(NOT ROTKIT_HAVE_IMAGE_RECORD)
        continue()
      endif()
      set(libraries rotkit::image_record ${ROTKIT_LEGOLAND_LINK})
    endif()
    rotkit_add_tests(rotkit_header_${stem}
      SOURCES headers/alone/${stem}.cpp $<TARGET_OBJECTS:rotkit_header_alone_test>
      LIBRARIES ${libraries})
    target_compile_options(rotkit_header_${stem} PRIVATE -O0)
  endforeach()
  foreach(source IN LISTS alone_sources)
    if(NOT source IN_LIST expected_sources)
      message(FATAL_ERROR "tests/headers/alone/${source} stands for no public header")
    endif()
  endforeach()
endif()

# --- packaging: a consumer against the installed tree and via add_subdirectory
set(pkg "${CMAKE_CURRENT_BINARY_DIR}/packaging")
set(consumer "${CMAKE_CURRENT_SOURCE_DIR}/packaging/consumer")
set(run_consumer "${CMAKE_CURRENT_SOURCE_DIR}/packaging/run_consumer.cmake")
add_test(NAME "packaging: cmake --install"
  COMMAND "${CMAKE_COMMAND}" --install "${PROJECT_BINARY_DIR}" --prefix "${pkg}/prefix")
add_test(NAME "packaging: find_package(rotkit) on the installed tree"
  COMMAND "${CMAKE_COMMAND}" -DSOURCE=${consumer} -DBINARY=${pkg}/find_package -DGENERATOR=${CMAKE_GENERATOR}
          "-DARGS=-DCMAKE_PREFIX_PATH=${pkg}/prefix" -P "${run_consumer}")
add_test(NAME "packaging: add_subdirectory(rotkit)"
  COMMAND "${CMAKE_COMMAND}" -DSOURCE=${consumer} -DBINARY=${pkg}/add_subdirectory -DGENERATOR=${CMAKE_GENERATOR}
          "-DARGS=-DCONSUMER_VIA_SUBDIRECTORY=ON;-DROTKIT_SOURCE_DIR=${PROJECT_SOURCE_DIR}" -P "${run_consumer}")
set_tests_properties("packaging: cmake --install" PROPERTIES FIXTURES_SETUP rotkit_installed LABELS packaging)
set_tests_properties("packaging: find_package(rotkit) on the installed tree" "packaging: add_subdirectory(rotkit)"
  PROPERTIES FIXTURES_REQUIRED rotkit_installed LABELS packaging)
if(ROTKIT_HAVE_IMAGE_RECORD)
  add_test(NAME "packaging: find_package(rotkit COMPONENTS precompiled opencv image_record)"
    COMMAND "${CMAKE_COMMAND}" -DSOURCE=${consumer} -DBINARY=${pkg}/find_package_opencv -DGENERATOR=${CMAKE_GENERATOR}
            "-DARGS=-DCMAKE_PREFIX_PATH=${pkg}/prefix;-DCONSUMER_WITH_OPENCV=ON" -P "${run_consumer}")
  set_tests_properties("packaging: find_package(rotkit COMPONENTS precompiled opencv image_record)"
    PROPERTIES FIXTURES_REQUIRED rotkit_installed LABELS packaging)
endif()
