# The AnisoQuad core: one library for the CLI, the tests and the wasm module.
add_library(aq_core STATIC
  mesh.cpp
  topology.cpp
  io.cpp
  io_obj.cpp
  io_gltf.cpp
  io_stl.cpp
  io_ply.cpp
  quad_split.cpp
  tinygltf_impl.cpp
  clean.cpp
  stats.cpp
  pipeline.cpp
  shapes.cpp
  aabb_tree.cpp
  metrics.cpp
  curvature.cpp
  cross_field.cpp
  dipoles.cpp
  incomplete_cholesky.cpp
  pgp.cpp
  lines.cpp
  extract.cpp
  elimination.cpp
  working_mesh.cpp
  creases.cpp
  cell_repair.cpp
  edge_collapse.cpp
  quad_pairing.cpp
  short_edges.cpp
  spacing_search.cpp
  memory.cpp
)
target_include_directories(aq_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(aq_core PUBLIC aq_thirdparty)
if(NOT EMSCRIPTEN)
  target_compile_options(aq_core PRIVATE -Wall -Wextra)
  find_package(Threads REQUIRED)
  target_link_libraries(aq_core PUBLIC Threads::Threads)
endif()
# tinygltf's implementation is third-party code: no warnings from it.
set_source_files_properties(tinygltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-w" SKIP_PRECOMPILE_HEADERS ON)
# Eigen is parsed once per build instead of once per file: about 2 s of every file's compile
# time, and the builds are most of ./test. (Emscripten 3.1.6 builds without: untested there.)
if(NOT EMSCRIPTEN)
  target_precompile_headers(aq_core PRIVATE <Eigen/Dense> <Eigen/Sparse> <vector> <string>
    <algorithm> <functional> <cmath>)
endif()
# tinygltf configuration must be identical in every translation unit that includes it.
target_compile_definitions(aq_core PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
  TINYGLTF_NO_EXTERNAL_IMAGE TINYGLTF_USE_CPP14)
