// --quads-only through the whole pipeline: 100 % quads, the input's
// topology, the budget counted on the final mesh, in both modes, and exact
// retargeting (the real models of ../shared/models: test_real_meshes.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "pipeline.h"
#include "quad_split.h"
#include "shapes.h"
#include "test_util.h"

using aq::test::expectPureQuads;

TEST(QuadsOnly, TorusInBothModes) {
  aq::Pipeline p;
  p.loadSoup(aq::shapes::torus(2.0, 0.6, 96, 32), "torus");
  for (aq::RemeshMode mode : {aq::RemeshMode::Anisotropic, aq::RemeshMode::Uniform}) {
    const std::string what = mode == aq::RemeshMode::Uniform ? "uniform" : "anisotropic";
    aq::RemeshOptions options;
    options.mode = mode;
    options.target_vertices = 1200;
    p.remesh(options);
    const int quad_dominant_faces = p.result().numFaces();
    const double quad_dominant_rms = p.statistics().error.rms;
    EXPECT_FALSE(p.statistics().output.quads_only);
    options.quads_only = true;
    p.remesh(options);
    expectPureQuads(p, what);
    EXPECT_NEAR(p.statistics().output.vertices, 1200, 0.05 * 1200) << what;
    EXPECT_TRUE(p.statistics().output.target_reached) << what;
    // Only the odd faces change (none on a torus of quads): about as many faces.
    EXPECT_NEAR(p.result().numFaces(), quad_dominant_faces, 0.1 * quad_dominant_faces) << what;
    // Smooth surface: the new points on it keep the error near the quad-dominant one.
    EXPECT_LT(p.statistics().error.rms, 1.25 * quad_dominant_rms) << what;
  }
}

// A retarget with --quads-only is still a re-extraction and gives exactly a
// fresh run's mesh (the budget counted on the split mesh both times).
TEST(QuadsOnly, RetargetEqualsFreshRun) {
  const aq::TriangleMesh torus = aq::shapes::torus(2.0, 0.6, 96, 32);
  aq::RemeshOptions options;
  options.quads_only = true;
  options.target_vertices = 2000;
  aq::Pipeline retargeted, fresh;
  retargeted.loadSoup(torus, "torus");
  fresh.loadSoup(torus, "torus");
  retargeted.remesh(options);
  retargeted.retarget(1000);
  options.target_vertices = 1000;
  fresh.remesh(options);
  expectPureQuads(retargeted, "retargeted");
  EXPECT_NEAR(retargeted.result().numVertices(), 1000, 50);
  EXPECT_EQ(retargeted.result().indices, fresh.result().indices);
  EXPECT_EQ(retargeted.result().positions, fresh.result().positions);
  EXPECT_EQ(retargeted.statistics().error.rms, fresh.statistics().error.rms);
  // The slider's path (no metrics) splits too.
  retargeted.retarget(1500, false);
  EXPECT_TRUE(retargeted.statistics().metrics_pending);
  EXPECT_EQ(retargeted.statistics().output.quads, retargeted.statistics().output.faces);
  EXPECT_NEAR(retargeted.result().numVertices(), 1500, 75);
}

// Anisotropically the pure quads keep the best of one elimination per
// piece length (RemeshOptions::quads_only_piece_lengths): the result is one
// of them exactly, and none of the others lies nearer the input (the choice
// measures 4000 samples a side, the report 20000: within 2 %).
TEST(QuadsOnly, AnisotropicKeepsTheBestElimination) {
  const aq::TriangleMesh ellipsoid = aq::shapes::ellipsoid(1.0, 0.6, 0.35, 4);
  aq::RemeshOptions options;
  options.quads_only = true;
  options.target_vertices = 1100;
  aq::Pipeline best;
  best.loadSoup(ellipsoid, "ellipsoid");
  best.remesh(options);
  expectPureQuads(best, "best");
  ASSERT_EQ(options.quads_only_piece_lengths.size(), 3u);
  bool found = false;
  double least_rms = 1e9, largest_rms = 0;
  for (double length : options.quads_only_piece_lengths) {
    aq::RemeshOptions single = options;
    single.quads_only_piece_lengths = {length};
    aq::Pipeline p;
    p.loadSoup(ellipsoid, "ellipsoid");
    p.remesh(single);
    least_rms = std::min(least_rms, p.statistics().error.rms);
    largest_rms = std::max(largest_rms, p.statistics().error.rms);
    if (p.result().indices == best.result().indices &&
        p.result().positions == best.result().positions) {
      found = true;
      // Its lines are the ones installed (the page's layers, the next retarget).
      EXPECT_EQ(best.statistics().dense.pieces, p.statistics().dense.pieces) << length;
      EXPECT_EQ(best.statistics().eliminated_lines, p.statistics().eliminated_lines) << length;
      EXPECT_EQ(best.keptLines(), p.keptLines()) << length;
    }
  }
  EXPECT_TRUE(found);
  EXPECT_LE(best.statistics().error.rms, 1.02 * least_rms);
  EXPECT_GT(largest_rms, 1.02 * least_rms);  // the choice matters here
}

// Within a bucket a retarget re-extracts every elimination and chooses as a
// fresh run does, whichever was installed.
TEST(QuadsOnly, RetargetWithinTheBucketEqualsFreshRun) {
  const aq::TriangleMesh ellipsoid = aq::shapes::ellipsoid(1.0, 0.6, 0.35, 4);
  aq::RemeshOptions options;
  options.quads_only = true;
  options.target_vertices = 1500;
  aq::Pipeline retargeted, fresh;
  retargeted.loadSoup(ellipsoid, "ellipsoid");
  fresh.loadSoup(ellipsoid, "ellipsoid");
  retargeted.remesh(options);
  const aq::PolygonMesh first = retargeted.result();
  EXPECT_FALSE(retargeted.retarget(1100));  // a re-extraction, not a remesh
  options.target_vertices = 1100;
  fresh.remesh(options);
  expectPureQuads(retargeted, "retargeted");
  EXPECT_EQ(retargeted.result().indices, fresh.result().indices);
  EXPECT_EQ(retargeted.result().positions, fresh.result().positions);
  EXPECT_FALSE(retargeted.retarget(1500));
  EXPECT_EQ(retargeted.result().indices, first.indices);
  EXPECT_EQ(retargeted.result().positions, first.positions);
}

TEST(QuadsOnly, MeshWithBoundary) {
  // An open cylinder: two boundary loops, whose midpoints stay on the rims.
  aq::Pipeline p;
  p.loadSoup(aq::shapes::cylinder(1.0, 3.0, 64, 48), "tube");
  aq::RemeshOptions options;
  options.quads_only = true;
  options.target_vertices = 800;
  p.remesh(options);
  expectPureQuads(p, "tube");
  EXPECT_EQ(p.statistics().output.boundary_loops, 2);
  EXPECT_NEAR(p.statistics().output.vertices, 800, 0.05 * 800);
  for (const aq::Vec3& v : p.result().positions) {
    EXPECT_GE(v.z(), -1e-9);
    EXPECT_LE(v.z(), 3.0 + 1e-9);
  }
}
