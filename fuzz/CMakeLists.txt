# libFuzzer targets (configure with clang: CXX=clang++-14 cmake -DAQ_FUZZ=ON ...).
foreach(target fuzz_obj fuzz_gltf fuzz_stl fuzz_ply fuzz_pipeline)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE aq_core)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
