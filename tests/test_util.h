// Helpers shared by the test suites.
#pragma once

#include <gtest/gtest.h>

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "io.h"
#include "pipeline.h"
#include "topology.h"

namespace aq::test {

/// Path of a real model in ../shared/models, or "" (and the test should skip) when absent.
// AQ_STRICT_ACCEPTANCE=1: the shared-model tests also assert the open
// issues' acceptance bounds that the pipeline does not meet on every model
// yet (quad share and budget of issue 15, budget and RMS of --quads-only);
// without it they print those figures and assert the rest.
inline bool strictAcceptance() {
  const char* v = std::getenv("AQ_STRICT_ACCEPTANCE");
  return v && std::string(v) == "1";
}

// The meshes of ../shared/models (its README: sources and licences), for
// the tests that sweep every one of them.
inline const std::vector<const char*>& sharedModelFiles() {
  static const std::vector<const char*> files = {"boot.obj",
                                                 "cheburashka.obj",
                                                 "fandisk.obj",
                                                 "fertility.obj",
                                                 "kitten.obj",
                                                 "lilium.obj",
                                                 "plane_holes.obj",
                                                 "prusa_extruder_cover.obj",
                                                 "prusa_x_end_idler.obj",
                                                 "rocker-arm.obj",
                                                 "scorpion.obj",
                                                 "skull_lowres.obj",
                                                 "spot.obj",
                                                 "stanford-bunny.obj",
                                                 "suzanne.obj",
                                                 "teapot.obj",
                                                 "trimesh_featuretype.obj",
                                                 "trimesh_plate_holes.obj",
                                                 "trimesh_tray_bottom.obj",
                                                 "truck.obj",
                                                 "voron_xy_joint_right_lower.obj"};
  return files;
}

// A GoogleTest name for a model file: its stem, other characters as '_'.
inline std::string modelTestName(const std::string& file) {
  std::string name = file.substr(0, file.find('.'));
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
}

inline std::string sharedModel(const std::string& file) {
  const std::string path = std::string(AQ_SHARED_MODELS) + "/" + file;
  std::ifstream probe(path);
  return probe ? path : std::string();
}

/// m with every position p replaced by p · scale + offset.
inline TriangleMesh translated(TriangleMesh m, const Vec3& offset, double scale = 1.0) {
  for (Vec3& p : m.positions) p = p * scale + offset;
  return m;
}

/// Appends `from` to `to` as a separate part (indices shifted).
inline void append(TriangleMesh& to, const TriangleMesh& from) {
  const int base = to.numVertices();
  to.positions.insert(to.positions.end(), from.positions.begin(), from.positions.end());
  for (const auto& t : from.triangles)
    to.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

inline std::vector<uint8_t> bytesOf(const std::string& text) {
  return std::vector<uint8_t>(text.begin(), text.end());
}

inline std::string textOf(const std::vector<uint8_t>& bytes) {
  return std::string(bytes.begin(), bytes.end());
}

/// The result is a manifold, oriented polygon mesh with the repaired input's
/// Euler characteristic, components and boundary loops (no holes).
inline void expectSameTopologyAsInput(const Pipeline& p, const std::string& what) {
  const PolygonMeshCheck c = checkPolygonMesh(p.result());
  const auto& in = p.statistics().input;
  EXPECT_TRUE(c.valid()) << what << ": nonmanifold edges " << c.nonmanifold_edges
                         << ", inconsistent " << c.inconsistent_edges << ", nonmanifold vertices "
                         << c.nonmanifold_vertices << ", degenerate faces " << c.degenerate_faces;
  EXPECT_EQ(c.euler_characteristic, in.euler_characteristic) << what;
  EXPECT_EQ(c.components, in.components) << what;
  EXPECT_EQ(c.boundary_loops, in.boundary_loops) << what;
  EXPECT_EQ(c.degenerate_faces, 0) << what;
}

/// What --quads-only promises of every result: all quads, the input's
/// topology, statistics that describe the final mesh.
inline void expectPureQuads(const Pipeline& p, const std::string& what) {
  const auto& s = p.statistics();
  expectSameTopologyAsInput(p, what);
  EXPECT_TRUE(s.output.quads_only) << what;
  EXPECT_EQ(s.output.quads, s.output.faces)
      << what << ": triangles " << s.output.triangles << ", other " << s.output.other_polygons;
  EXPECT_EQ(s.output.faces, p.result().numFaces()) << what;
  EXPECT_EQ(s.output.vertices, p.result().numVertices()) << what;
  EXPECT_EQ(s.quality.quad_fraction, 1.0) << what;
}

}  // namespace aq::test

/// Skips the current test when ../shared/models/FILE is absent; sets `var` to its path.
#define AQ_REQUIRE_SHARED_MODEL(var, file)               \
  const std::string var = ::aq::test::sharedModel(file); \
  if (var.empty()) GTEST_SKIP() << "../shared/models/" << file << " absent: skipping test"
