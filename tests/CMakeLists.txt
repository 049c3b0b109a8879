find_package(GTest REQUIRED)
include(GoogleTest)

# Real models live outside the repository; tests that need them skip when absent.
get_filename_component(AQ_SHARED_MODELS "${PROJECT_SOURCE_DIR}/../shared/models" ABSOLUTE)

# One test binary; every suite adds its file here.
add_executable(aq_tests
  test_metrics.cpp
  test_mesh.cpp
  test_obj.cpp
  test_cross_field.cpp
  test_dipoles.cpp
  test_curvature.cpp
  test_gltf.cpp
  test_clean.cpp
  test_models.cpp
  test_cli.cpp
  test_topology.cpp
  test_elimination.cpp
  test_pipeline.cpp
  test_pgp.cpp
  test_incomplete_cholesky.cpp
  test_lines.cpp
  test_extract.cpp
  test_hostile.cpp
  test_hostile_files.cpp
  test_working_mesh.cpp
  test_edge_collapse.cpp
  test_cell_repair.cpp
  test_quad_pairing.cpp
  test_short_edges.cpp
  test_spacing_search.cpp
  test_stl.cpp
  test_ply.cpp
  test_quad_split.cpp
  test_creases.cpp
  test_quads_only.cpp
  test_real_meshes.cpp
  test_main.cpp
)
target_link_libraries(aq_tests PRIVATE aq_core GTest::gtest)
target_compile_options(aq_tests PRIVATE -Wall -Wextra)
# GoogleTest and Eigen are parsed once, not in each of the suites (see core/CMakeLists.txt).
target_precompile_headers(aq_tests PRIVATE <gtest/gtest.h> <Eigen/Dense> <vector> <string>
  <algorithm> <cmath>)
target_compile_definitions(aq_tests PRIVATE
  AQ_SHARED_MODELS="${AQ_SHARED_MODELS}"
  AQ_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AQ_CLI_PATH="$<TARGET_FILE:anisoquad>")
add_dependencies(aq_tests anisoquad)
gtest_discover_tests(aq_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
