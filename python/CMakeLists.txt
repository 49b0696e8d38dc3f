# rotkit's Python module, built by scikit-build-core (`pip install .` at the
# repository root) against the same headers as the C++ library.

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module ${SKBUILD_SABI_COMPONENT})
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

if(NOT ROTKIT_HAVE_IMAGE_RECORD)
  message(FATAL_ERROR "rotkit's Python module needs OpenCV (libopencv-dev), libexif (libexif-dev) and nlohmann_json "
                      "(nlohmann-json3-dev) for rotkit.legoland, which computes what the command line computes")
endif()

# The stable ABI where nanobind has it (CPython 3.12 and later); below, a
# wheel for the running interpreter.
nanobind_add_module(_core STABLE_ABI NB_STATIC NB_SUPPRESS_WARNINGS NOMINSIZE
  src/module.cpp src/rotation.cpp src/estimators.cpp src/legoland.cpp)
target_link_libraries(_core PRIVATE rotkit::image_record ${ROTKIT_LEGOLAND_LINK})
target_include_directories(_core PRIVATE src)
rotkit_project_target(_core)

# The stub includes the private kernels (_quat_compose, ...) that the
# package's Python modules call, so that a type checker checks those calls.
nanobind_add_stub(_core_stub MODULE rotkit._core OUTPUT _core.pyi INCLUDE_PRIVATE
  PYTHON_PATH "${CMAKE_CURRENT_BINARY_DIR}/stub_path" DEPENDS _core MARKER_FILE py.typed)
# The stub generator imports rotkit._core: give it a package of that name.
add_custom_command(TARGET _core POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E make_directory "${CMAKE_CURRENT_BINARY_DIR}/stub_path/rotkit"
  COMMAND ${CMAKE_COMMAND} -E touch "${CMAKE_CURRENT_BINARY_DIR}/stub_path/rotkit/__init__.py"
  COMMAND ${CMAKE_COMMAND} -E copy "$<TARGET_FILE:_core>" "${CMAKE_CURRENT_BINARY_DIR}/stub_path/rotkit/")

install(TARGETS _core LIBRARY DESTINATION rotkit)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_core.pyi" "${CMAKE_CURRENT_BINARY_DIR}/py.typed" DESTINATION rotkit)
