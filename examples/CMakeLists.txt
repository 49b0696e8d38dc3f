# Examples, the rotkit-legoland command line and the YUD evaluation.
add_executable(rotkit-example-rotations rotations.cpp)
target_link_libraries(rotkit-example-rotations PRIVATE rotkit::rotkit)
rotkit_project_target(rotkit-example-rotations)

if(ROTKIT_HAVE_OPENCV)
  find_package(CLI11 QUIET)
  find_package(nlohmann_json 3 QUIET)
endif()
if(ROTKIT_HAVE_OPENCV AND CLI11_FOUND AND nlohmann_json_FOUND)

  add_executable(rotkit-legoland rotkit_legoland.cpp)
  target_link_libraries(rotkit-legoland PRIVATE rotkit::legoland rotkit::opencv opencv_imgcodecs CLI11::CLI11
                                                nlohmann_json::nlohmann_json)
  rotkit_project_target(rotkit-legoland)
  if(ROTKIT_INSTALL)
    install(TARGETS rotkit-legoland RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()

  option(ROTKIT_BUILD_YUD_EVAL "Build rotkit-yud-eval, the York Urban Database evaluation" ON)
  if(ROTKIT_BUILD_YUD_EVAL)
    add_executable(rotkit-yud-eval yud_evaluation.cpp)
    target_link_libraries(rotkit-yud-eval PRIVATE rotkit::legoland rotkit::opencv opencv_imgcodecs CLI11::CLI11)
    rotkit_project_target(rotkit-yud-eval)
  endif()
  set(ROTKIT_HAVE_CLI ON PARENT_SCOPE)
elseif(ROTKIT_HAVE_OPENCV)
  message(STATUS "rotkit: CLI11 or nlohmann_json not found; rotkit-legoland and rotkit-yud-eval are not built")
endif()
