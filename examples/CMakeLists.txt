# Examples, the rotkit-legoland command line and the YUD evaluation.
add_executable(rotkit-example-rotations rotations.cpp)
target_link_libraries(rotkit-example-rotations PRIVATE rotkit::rotkit)
rotkit_project_target(rotkit-example-rotations)

if(ROTKIT_HAVE_OPENCV)
  find_package(CLI11 QUIET)
  find_package(Threads REQUIRED)  # rotkit-legoland --jobs
  if(NOT ROTKIT_HAVE_IMAGE_RECORD)
    message(FATAL_ERROR "rotkit-legoland needs libexif (libexif-dev) and nlohmann_json (nlohmann-json3-dev)")
  endif()
endif()
if(ROTKIT_HAVE_OPENCV AND CLI11_FOUND AND ROTKIT_HAVE_IMAGE_RECORD)

  # --sequence reads videos (OpenCV's videoio, with its built-in AVI/MJPEG)
  find_package(OpenCV REQUIRED COMPONENTS videoio)
  add_executable(rotkit-legoland rotkit_legoland.cpp)
  target_link_libraries(rotkit-legoland PRIVATE rotkit::image_record ${ROTKIT_LEGOLAND_LINK} CLI11::CLI11 Threads::Threads
                                                opencv_videoio)
  rotkit_project_target(rotkit-legoland)
  if(ROTKIT_INSTALL)
    install(TARGETS rotkit-legoland RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()

  if(ROTKIT_BUILD_YUD_EVAL)
    add_executable(rotkit-yud-eval yud_evaluation.cpp)
    target_link_libraries(rotkit-yud-eval PRIVATE rotkit::opencv rotkit::exif ${ROTKIT_LEGOLAND_LINK} CLI11::CLI11)
    rotkit_project_target(rotkit-yud-eval)
  endif()
  set(ROTKIT_HAVE_CLI ON PARENT_SCOPE)
elseif(ROTKIT_HAVE_OPENCV)
  message(STATUS "rotkit: CLI11 not found; rotkit-legoland and rotkit-yud-eval are not built")
endif()
