# Examples, and the rotkit-legoland command line.
add_executable(rotkit-example-rotations rotations.cpp)
target_link_libraries(rotkit-example-rotations PRIVATE rotkit::rotkit)
rotkit_project_target(rotkit-example-rotations)
