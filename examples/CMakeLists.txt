# Examples, the rotkit-legoland command line and the YUD evaluation.
add_executable(rotkit-example-rotations rotations.cpp)
target_link_libraries(rotkit-example-rotations PRIVATE rotkit::rotkit)
rotkit_project_target(rotkit-example-rotations)

if(ROTKIT_HAVE_OPENCV)
  find_package(CLI11 QUIET)
  find_package(nlohmann_json 3 QUIET)
  find_package(Threads REQUIRED)  # rotkit-legoland --jobs
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LIBEXIF REQUIRED IMPORTED_TARGET GLOBAL libexif)  # the focal length of photographs
endif()
if(ROTKIT_HAVE_OPENCV AND CLI11_FOUND AND nlohmann_json_FOUND)

  add_executable(rotkit-legoland rotkit_legoland.cpp)
  target_link_libraries(rotkit-legoland PRIVATE rotkit::legoland rotkit::opencv opencv_imgcodecs CLI11::CLI11
                                                nlohmann_json::nlohmann_json Threads::Threads PkgConfig::LIBEXIF)
  rotkit_project_target(rotkit-legoland)
  if(ROTKIT_INSTALL)
    install(TARGETS rotkit-legoland RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()

  option(ROTKIT_BUILD_YUD_EVAL "Build the evaluations: rotkit-yud-eval (York Urban Database) and rotkit-protocols (synthetic)" ON)
  if(ROTKIT_BUILD_YUD_EVAL)
    add_executable(rotkit-yud-eval yud_evaluation.cpp)
    target_link_libraries(rotkit-yud-eval PRIVATE rotkit::legoland rotkit::opencv opencv_imgcodecs CLI11::CLI11
                                                  PkgConfig::LIBEXIF)
    rotkit_project_target(rotkit-yud-eval)
    # the synthetic protocols of the README (seeded scenes of tests/support)
    add_executable(rotkit-protocols legoland_protocols.cpp)
    target_link_libraries(rotkit-protocols PRIVATE rotkit::legoland CLI11::CLI11)
    target_include_directories(rotkit-protocols PRIVATE ${PROJECT_SOURCE_DIR}/tests)
    rotkit_project_target(rotkit-protocols)
  endif()
  set(ROTKIT_HAVE_CLI ON PARENT_SCOPE)
elseif(ROTKIT_HAVE_OPENCV)
  message(STATUS "rotkit: CLI11 or nlohmann_json not found; rotkit-legoland and rotkit-yud-eval are not built")
endif()
