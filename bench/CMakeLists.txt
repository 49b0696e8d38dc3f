# Google Benchmark suites: built when rotkit is the top-level project, never
# installed. CI runs each once as a smoke test.
find_package(benchmark 1.7 REQUIRED)

function(rotkit_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "LIBRARIES" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE benchmark::benchmark rotkit_synthetic ${ARG_LIBRARIES})
  rotkit_project_target(${name})
endfunction()

rotkit_add_benchmark(bench_representations LIBRARIES rotkit::rotkit)
rotkit_add_benchmark(bench_estimators LIBRARIES rotkit::rotkit)
rotkit_add_benchmark(bench_legoland LIBRARIES ${ROTKIT_LEGOLAND_LINK})
if(TARGET rotkit::opencv AND TARGET rotkit-legoland)
  rotkit_add_benchmark(bench_detection LIBRARIES rotkit::opencv ${ROTKIT_LEGOLAND_LINK})
endif()
