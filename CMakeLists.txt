cmake_minimum_required(VERSION 3.16)
project(AnisoQuad VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AQ_BUILD_TESTS "Build the GoogleTest suites" ON)
option(AQ_BUILD_BENCH "Build the benchmarks" ON)
option(AQ_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AQ_FUZZ "Build the libFuzzer targets (clang only; implies AQ_SANITIZE)" OFF)
if(AQ_FUZZ)
  set(AQ_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Same floating-point results natively and in WebAssembly (no fused multiply-add).
add_compile_options(-ffp-contract=off)

if(AQ_SANITIZE)
  # -O1 with line tables only: what the sanitizers need for their reports, and
  # a third less compile time than -O2 -g (the sanitizer builds dominate ./test).
  string(REGEX REPLACE "-O[0-9s]|-g[0-9]?" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
  string(REGEX REPLACE "-O[0-9s]|-g[0-9]?" "" CMAKE_C_FLAGS_RELWITHDEBINFO "${CMAKE_C_FLAGS_RELWITHDEBINFO}")
  add_compile_options(-O1 -g1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- third-party headers -------------------------------------------------
if(EMSCRIPTEN)
  # Stage tinygltf and nlohmann/json into the build tree: putting
  # /usr/include on the include path would pull host libc headers into wasm.
  set(AQ_STAGED_INCLUDE ${CMAKE_BINARY_DIR}/staged_include)
  file(MAKE_DIRECTORY ${AQ_STAGED_INCLUDE})
  file(COPY /usr/include/tiny_gltf.h DESTINATION ${AQ_STAGED_INCLUDE})
  file(COPY /usr/include/nlohmann DESTINATION ${AQ_STAGED_INCLUDE})
  file(COPY /usr/include/eigen3/Eigen DESTINATION ${AQ_STAGED_INCLUDE})
  add_library(aq_thirdparty INTERFACE)
  target_include_directories(aq_thirdparty SYSTEM INTERFACE ${AQ_STAGED_INCLUDE})
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(nlohmann_json 3 REQUIRED)
  find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
  add_library(aq_thirdparty INTERFACE)
  target_link_libraries(aq_thirdparty INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
  target_include_directories(aq_thirdparty SYSTEM INTERFACE ${TINYGLTF_INCLUDE_DIR})
endif()

# ---- the core library ----------------------------------------------------
add_subdirectory(core)

if(EMSCRIPTEN)
  add_subdirectory(wasm_bindings)
else()
  add_subdirectory(cli)
  if(AQ_FUZZ)
    add_subdirectory(fuzz)
  endif()
  if(AQ_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(AQ_BUILD_BENCH)
    find_package(benchmark QUIET)
    if(benchmark_FOUND)
      add_subdirectory(bench)
    endif()
  endif()
endif()
