# libFuzzer targets (clang only): cmake -DCMAKE_CXX_COMPILER=clang++
# -DROTKIT_BUILD_FUZZERS=ON, then run_fuzzers.sh (tools/dev.sh fuzz does both).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ROTKIT_BUILD_FUZZERS needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(ROTKIT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

function(rotkit_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ROTKIT_LEGOLAND_LINK})
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  rotkit_project_target(${name})
  target_compile_options(${name} PRIVATE ${ROTKIT_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${ROTKIT_FUZZ_FLAGS})
endfunction()

rotkit_add_fuzzer(fuzz_segments_file)
rotkit_add_fuzzer(fuzz_rotation)
rotkit_add_fuzzer(fuzz_estimators)
rotkit_add_fuzzer(fuzz_legoland)

# Every committed corpus input (the seeds and each finding's regression-*
# input) replayed once as a CTest, so a finding stays fixed without fuzzing.
if(ROTKIT_BUILD_TESTS)
  foreach(name fuzz_segments_file fuzz_rotation fuzz_estimators fuzz_legoland)
    string(REGEX REPLACE "^fuzz_" "" kind "${name}")
    file(GLOB inputs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${kind}/*")
    add_test(NAME "fuzz corpus replay: ${name}" COMMAND ${name} -runs=1 ${inputs})
    set_tests_properties("fuzz corpus replay: ${name}" PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
endif()
