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
# A developer's build (tools/dev.sh) links the precompiled legoland of its
# release tree, built from the same checkout with the same compiler, instead
# of instantiating the estimators a second time here (src/legoland.cpp: 17 s
# instead of 42 s); `pip install .` alone compiles them. Read once and not
# kept in the cache, so that a later `pip install .` without it stands alone.
set(python_legoland_library "${ROTKIT_PYTHON_LEGOLAND_LIBRARY}")
unset(ROTKIT_PYTHON_LEGOLAND_LIBRARY CACHE)
if(python_legoland_library)
  if(NOT EXISTS "${python_legoland_library}")
    message(FATAL_ERROR "ROTKIT_PYTHON_LEGOLAND_LIBRARY: no file ${python_legoland_library}")
  endif()
  add_library(rotkit_python_legoland STATIC IMPORTED)
  set_target_properties(rotkit_python_legoland PROPERTIES IMPORTED_LOCATION "${python_legoland_library}"
    INTERFACE_COMPILE_DEFINITIONS ROTKIT_LEGOLAND_PRECOMPILED INTERFACE_LINK_LIBRARIES rotkit::legoland)
  set(python_legoland rotkit_python_legoland)
else()
  set(python_legoland ${ROTKIT_LEGOLAND_LINK})
endif()
target_link_libraries(_core PRIVATE rotkit::image_record ${python_legoland})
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
