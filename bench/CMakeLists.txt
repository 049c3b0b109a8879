# Benchmarks (Google Benchmark): each prints numbers, none asserts on time.
get_filename_component(AQ_SHARED_MODELS "${PROJECT_SOURCE_DIR}/../shared/models" ABSOLUTE)
function(aq_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE aq_core benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE AQ_SHARED_MODELS="${AQ_SHARED_MODELS}")
endfunction()
# aq_add_benchmark(bench_NAME bench_NAME.cpp)   <- one line per benchmark below
aq_add_benchmark(bench_metrics bench_metrics.cpp)
add_executable(compare_modes compare_modes.cpp)
target_link_libraries(compare_modes PRIVATE aq_core)
target_compile_definitions(compare_modes PRIVATE AQ_SHARED_MODELS="${AQ_SHARED_MODELS}")
aq_add_benchmark(bench_field bench_field.cpp)
aq_add_benchmark(bench_pgp bench_pgp.cpp)
