cmake_minimum_required(VERSION 3.21)

project(rotkit
  VERSION 0.1.0
  DESCRIPTION "Header-only C++17 library for 3D rotations after Förstner (1999), with legoland camera rotation from lines"
  LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(ROTKIT_BUILD_TESTS "Build rotkit's tests" ${PROJECT_IS_TOP_LEVEL})
option(ROTKIT_BUILD_BENCHMARKS "Build rotkit's Google Benchmark suites" ${PROJECT_IS_TOP_LEVEL})
option(ROTKIT_BUILD_EXAMPLES "Build the examples and the rotkit-legoland command line" ${PROJECT_IS_TOP_LEVEL})
option(ROTKIT_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(ROTKIT_INSTALL "Generate rotkit's install rules" ${PROJECT_IS_TOP_LEVEL})
option(ROTKIT_WITH_OPENCV "Provide rotkit::opencv (LSD detection, overlays) when OpenCV is found" ON)
option(ROTKIT_BUILD_PYTHON "Build the Python module rotkit._core (pip install . sets it)" OFF)
option(ROTKIT_SANITIZE "Build the project's own targets with AddressSanitizer and UBSan" OFF)
option(ROTKIT_BUILD_YUD_EVAL "Build the evaluations: rotkit-yud-eval (York Urban Database, examples/) and rotkit-protocols (synthetic, tests/protocols)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# --- the libraries: header-only INTERFACE targets ---------------------------
add_library(rotkit INTERFACE)
add_library(rotkit::rotkit ALIAS rotkit)
target_include_directories(rotkit INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rotkit INTERFACE Eigen3::Eigen)
target_compile_features(rotkit INTERFACE cxx_std_17)

add_library(rotkit_legoland INTERFACE)
add_library(rotkit::legoland ALIAS rotkit_legoland)
set_target_properties(rotkit_legoland PROPERTIES EXPORT_NAME legoland)
target_link_libraries(rotkit_legoland INTERFACE rotkit)

# The precompiled mode: legoland's double versions compiled once
# (src/legoland/), for projects that call legoland from many files. Linking
# rotkit::legoland_precompiled defines ROTKIT_LEGOLAND_PRECOMPILED, which
# declares those instantiations extern in the headers.
option(ROTKIT_BUILD_PRECOMPILED "Build rotkit::legoland_precompiled (legoland's double versions, compiled once)" ON)
if(ROTKIT_BUILD_PRECOMPILED)
  add_library(rotkit_legoland_precompiled STATIC
    src/legoland/camera.cpp src/legoland/vanishing_points.cpp src/legoland/grouping.cpp
    src/legoland/sphere_clustering.cpp src/legoland/camera_estimate.cpp src/legoland/horizon.cpp
    src/legoland/atlanta.cpp)
  add_library(rotkit::legoland_precompiled ALIAS rotkit_legoland_precompiled)
  set_target_properties(rotkit_legoland_precompiled PROPERTIES EXPORT_NAME legoland_precompiled
    POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(rotkit_legoland_precompiled PUBLIC rotkit_legoland)
  target_compile_definitions(rotkit_legoland_precompiled PUBLIC ROTKIT_LEGOLAND_PRECOMPILED)
  if(NOT PROJECT_IS_TOP_LEVEL)
    set_target_properties(rotkit_legoland_precompiled PROPERTIES EXCLUDE_FROM_ALL ON)  # built when linked
  endif()
  # rotkit's own tests, programs and benchmarks use it: each of their files
  # would otherwise instantiate the estimators again.
  set(ROTKIT_LEGOLAND_LINK rotkit::legoland_precompiled)
else()
  set(ROTKIT_LEGOLAND_LINK rotkit::legoland)
endif()

set(ROTKIT_HAVE_OPENCV OFF)
if(ROTKIT_WITH_OPENCV)
  find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs ximgproc calib3d)
  if(OpenCV_FOUND)
    set(ROTKIT_HAVE_OPENCV ON)
    add_library(rotkit_opencv INTERFACE)
    add_library(rotkit::opencv ALIAS rotkit_opencv)
    set_target_properties(rotkit_opencv PROPERTIES EXPORT_NAME opencv)
    target_link_libraries(rotkit_opencv INTERFACE rotkit_legoland opencv_core opencv_imgproc opencv_imgcodecs opencv_ximgproc opencv_calib3d)
  else()
    message(STATUS "rotkit: OpenCV not found; rotkit::opencv and the rotkit-legoland CLI are not built")
  endif()
endif()

# rotkit::exif (legoland/exif.hpp): a photograph's focal length as a prior of
# c, with libexif. rotkit::image_record (legoland/image_record.hpp): an
# image's estimate as the record the command line prints and Python returns,
# with OpenCV, libexif and nlohmann_json. The programs and Python use them.
set(ROTKIT_HAVE_IMAGE_RECORD OFF)
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBEXIF QUIET IMPORTED_TARGET GLOBAL libexif)
endif()
find_package(nlohmann_json 3 QUIET)
if(LIBEXIF_FOUND)
  add_library(rotkit_exif INTERFACE)
  add_library(rotkit::exif ALIAS rotkit_exif)
  set_target_properties(rotkit_exif PROPERTIES EXPORT_NAME exif)
  target_link_libraries(rotkit_exif INTERFACE rotkit_legoland PkgConfig::LIBEXIF)
  if(ROTKIT_HAVE_OPENCV AND nlohmann_json_FOUND)
    set(ROTKIT_HAVE_IMAGE_RECORD ON)
    add_library(rotkit_image_record INTERFACE)
    add_library(rotkit::image_record ALIAS rotkit_image_record)
    set_target_properties(rotkit_image_record PROPERTIES EXPORT_NAME image_record)
    target_link_libraries(rotkit_image_record INTERFACE rotkit_opencv rotkit_exif nlohmann_json::nlohmann_json)
  endif()
endif()

# --- the project's own targets: warnings as errors, optional sanitizers ----
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(RotkitProjectOptions)
if(TARGET rotkit_legoland_precompiled)
  rotkit_project_target(rotkit_legoland_precompiled)
endif()

# The seeded synthetic data that the tests, the benchmarks and
# rotkit-protocols share (synthetic/: random draws, Manhattan and Atlanta
# scenes). Not part of the library: never installed.
if(ROTKIT_BUILD_TESTS OR ROTKIT_BUILD_BENCHMARKS)
  add_library(rotkit_synthetic INTERFACE)
  target_include_directories(rotkit_synthetic INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(rotkit_synthetic INTERFACE rotkit_legoland)
endif()

# Examples first: the tests exercise the rotkit-legoland program.
if(ROTKIT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(ROTKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ROTKIT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(ROTKIT_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(ROTKIT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# --- install and package ------------------------------------------------------
if(ROTKIT_INSTALL)
  set(ROTKIT_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/rotkit")
  install(DIRECTORY include/rotkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS rotkit rotkit_legoland EXPORT rotkitTargets)
  install(EXPORT rotkitTargets NAMESPACE rotkit:: DESTINATION ${ROTKIT_CMAKE_DIR})
  if(TARGET rotkit_legoland_precompiled)
    install(TARGETS rotkit_legoland_precompiled EXPORT rotkitPrecompiledTargets)
    install(EXPORT rotkitPrecompiledTargets NAMESPACE rotkit:: DESTINATION ${ROTKIT_CMAKE_DIR})
  endif()
  if(ROTKIT_HAVE_OPENCV)
    install(TARGETS rotkit_opencv EXPORT rotkitOpenCVTargets)
    install(EXPORT rotkitOpenCVTargets NAMESPACE rotkit:: DESTINATION ${ROTKIT_CMAKE_DIR})
  endif()
  if(TARGET rotkit_exif)
    install(TARGETS rotkit_exif EXPORT rotkitExifTargets)
    install(EXPORT rotkitExifTargets NAMESPACE rotkit:: DESTINATION ${ROTKIT_CMAKE_DIR})
  endif()
  if(ROTKIT_HAVE_IMAGE_RECORD)
    install(TARGETS rotkit_image_record EXPORT rotkitImageRecordTargets)
    install(EXPORT rotkitImageRecordTargets NAMESPACE rotkit:: DESTINATION ${ROTKIT_CMAKE_DIR})
  endif()
  configure_package_config_file(cmake/rotkitConfig.cmake.in
    "${CMAKE_CURRENT_BINARY_DIR}/rotkitConfig.cmake"
    INSTALL_DESTINATION ${ROTKIT_CMAKE_DIR})
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/rotkitConfigVersion.cmake"
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES
    "${CMAKE_CURRENT_BINARY_DIR}/rotkitConfig.cmake"
    "${CMAKE_CURRENT_BINARY_DIR}/rotkitConfigVersion.cmake"
    DESTINATION ${ROTKIT_CMAKE_DIR})
endif()
