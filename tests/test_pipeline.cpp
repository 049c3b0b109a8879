// The whole pipeline in anisotropic mode: the paper's claim (lower error than
// uniform sampling at the same vertex budget), validity for every budget, and
// exact retargeting from the kept elimination sequence.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "elimination.h"
#include "errors.h"
#include "pipeline.h"
#include "shapes.h"
#include "test_util.h"
#include "topology.h"

namespace {

using aq::test::expectSameTopologyAsInput;

double quadFraction(const aq::Pipeline& p) {
  const auto& o = p.statistics().output;
  return o.faces ? double(o.quads) / o.faces : 0.0;
}

}  // namespace

TEST(AnisotropicPipeline, TorusStaysPureQuad) {
  aq::Pipeline p;
  p.loadSoup(aq::shapes::torus(2.0, 0.5, 96, 32), "torus");
  aq::RemeshOptions options;
  options.target_vertices = 600;
  p.remesh(options);
  expectSameTopologyAsInput(p, "torus");
  const auto& o = p.statistics().output;
  EXPECT_EQ(o.quads, o.faces) << "triangles " << o.triangles << ", other " << o.other_polygons;
  EXPECT_EQ(p.statistics().quality.irregular_vertices, 0);
  EXPECT_NEAR(o.vertices, 600, 0.05 * 600);
  EXPECT_GT(p.statistics().eliminated_lines, 0);
}

// A scan's noise, finer than a cell: an ellipsoid of 82k faces with noise of
// half an edge (its faces fold) gives the quad mesh of the ellipsoid in both
// modes, with the smooth ellipsoid's 8 singularities (its four umbilics).
// Before: 2349 singularities anisotropically, and uniformly 2039 with 23 % of
// the area repaired.
TEST(AnisotropicPipeline, NoiseFinerThanTheEdgesKeepsTheFieldOfTheSurface) {
  aq::TriangleMesh noisy = aq::shapes::ellipsoid(1.0, 0.7, 0.4, 6);  // edges about 0.014
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss(0.0, 0.004);
  for (aq::Vec3& p : noisy.positions) p += aq::Vec3(gauss(rng), gauss(rng), gauss(rng));
  for (const aq::RemeshMode mode : {aq::RemeshMode::Anisotropic, aq::RemeshMode::Uniform}) {
    aq::Pipeline p;
    p.loadSoup(noisy, "noisy ellipsoid");
    aq::RemeshOptions options;
    options.mode = mode;
    options.target_vertices = 1000;
    p.remesh(options);
    const std::string what =
        mode == aq::RemeshMode::Uniform ? "noisy ellipsoid, uniform" : "noisy ellipsoid";
    expectSameTopologyAsInput(p, what);
    const auto& s = p.statistics();
    std::printf("%s: %d singularities, %d vertices, %.1f %% quads, %.3f of the area repaired\n",
                what.c_str(), s.singularities, s.output.vertices, 100 * quadFraction(p),
                s.output.repaired_area_fraction);
    EXPECT_LE(s.singularities, 16) << what;
    EXPECT_NEAR(s.output.vertices, 1000, 50) << what;
    EXPECT_GE(quadFraction(p), 0.85) << what;
    EXPECT_LT(s.output.repaired_area_fraction, 0.02) << what;
  }
}

TEST(AnisotropicPipeline, BeatsUniformOnFandisk) {
  AQ_REQUIRE_SHARED_MODEL(path, "fandisk.obj");
  aq::Pipeline p;
  p.loadFile(path);
  for (int budget : {1000, 2000}) {
    aq::RemeshOptions options;
    options.target_vertices = budget;
    options.mode = aq::RemeshMode::Uniform;
    p.remesh(options);
    expectSameTopologyAsInput(p, "uniform");
    const double uniform_rms = p.statistics().error.rms;
    const int uniform_vertices = p.statistics().output.vertices;
    options.mode = aq::RemeshMode::Anisotropic;
    p.remesh(options);
    expectSameTopologyAsInput(p, "anisotropic");
    const double anisotropic_rms = p.statistics().error.rms;
    const int anisotropic_vertices = p.statistics().output.vertices;
    std::printf(
        "fandisk @%d: uniform %d vertices RMS %.5f, anisotropic %d vertices RMS %.5f (ratio "
        "%.2f)\n",
        budget, uniform_vertices, uniform_rms, anisotropic_vertices, anisotropic_rms,
        anisotropic_rms / uniform_rms);
    // Same budget (both within 5 % of it), lower error.
    EXPECT_NEAR(uniform_vertices, budget, 0.05 * budget);
    EXPECT_NEAR(anisotropic_vertices, budget, 0.05 * budget);
    EXPECT_LT(anisotropic_rms, uniform_rms) << "budget " << budget;
  }
}

// Issue 18: a flat face across a tip cuts it off, which the RMS hardly sees
// and the Hausdorff distance does. With the bulge cost the elimination
// joins bent cells late.
TEST(AnisotropicPipeline, BentCellsJoinLateAndTheHausdorffDistanceFalls) {
  auto hausdorff = [](const aq::TriangleMesh& mesh, int budget, double bulge) {
    aq::Pipeline p;
    p.loadSoup(mesh, "shape");
    aq::RemeshOptions options;
    options.target_vertices = budget;
    options.bulge_cost = bulge;
    p.remesh(options);
    expectSameTopologyAsInput(p, "bulge cost");
    EXPECT_NEAR(p.statistics().output.vertices, budget, 0.05 * budget);
    return p.statistics().error.hausdorff;
  };
  // A spindle (semi-axes 6, 1, 1): its tips are bent both ways, its middle
  // only around the axis. Without the bulge cost the lines around a tip may
  // go early and a flat face caps it: at 300 vertices, Hausdorff 0.0179
  // against 0.0116 with it; at 200 and 500 both keep the tips.
  const aq::TriangleMesh spindle = aq::shapes::ellipsoid(6, 1, 1, 5);
  for (int budget : {200, 300, 500}) {
    const double free = hausdorff(spindle, budget, 0.0), priced = hausdorff(spindle, budget, 0.15);
    std::printf("spindle @%d: Hausdorff %.5f free, %.5f with the bulge cost\n", budget, free,
                priced);
    EXPECT_LE(priced, 1.02 * free) << "budget " << budget;
    if (budget == 300) {
      EXPECT_LT(priced, 0.8 * free);
    }
  }
}

// Issue 18: both weights of E(L) matter at their defaults, and the metric
// does not depend on the model's units.
TEST(AnisotropicPipeline, VolumeWeightChangesTheMeshAndScaleDoesNot) {
  AQ_REQUIRE_SHARED_MODEL(path, "spot.obj");
  const aq::TriangleMesh mesh = aq::readMeshFile(path);
  auto run = [](const aq::TriangleMesh& m, double alpha_v) {
    aq::Pipeline p;
    p.loadSoup(m, "spot");
    aq::RemeshOptions options;
    options.target_vertices = 1000;
    options.alpha_n = 0.8;
    options.alpha_v = alpha_v;
    p.remesh(options);
    expectSameTopologyAsInput(p, "spot");
    return std::make_pair(p.result(), p.eliminationSequence().order);
  };
  const auto [low, low_order] = run(mesh, 0.2);
  const auto [high, high_order] = run(mesh, 0.8);
  EXPECT_NE(low_order, high_order) << "αv alone did not change the elimination order";
  EXPECT_TRUE(low.indices != high.indices || low.positions != high.positions)
      << "αv alone did not change the mesh";
  // E(L) of the real dense lines is the same in any units: scale them by 1000.
  aq::Pipeline p;
  p.loadSoup(mesh, "spot");
  aq::RemeshOptions options;
  options.target_vertices = 1000;
  p.remesh(options);
  aq::LineGraph scaled = p.denseLines();
  for (aq::LineNode& n : scaled.nodes) n.position *= 1000.0;
  scaled.spacing *= 1000.0;
  const std::vector<double> e = aq::lineErrors(p.denseLines());
  const std::vector<double> e_scaled = aq::lineErrors(scaled);
  ASSERT_EQ(e.size(), e_scaled.size());
  double ev_share = 0;
  for (size_t l = 0; l < e.size(); ++l) EXPECT_NEAR(e_scaled[l], e[l], 1e-9) << "line " << l;
  // And the volume term is a real share of E on this model, not a tie-breaker.
  aq::EliminationOptions only_normals;
  only_normals.alpha_v = 0.0;
  const std::vector<double> en = aq::lineErrors(p.denseLines(), only_normals);
  double sum = 0;
  for (size_t l = 0; l < e.size(); ++l) {
    ev_share += e[l] - en[l];
    sum += e[l];
  }
  EXPECT_GT(ev_share, 0.1 * sum);
}

namespace {

// Remeshes a model at 2000 and retargets it from 300 to its dense count
// (the slider's path: no metrics).
void expectValidForEveryBudgetByRetargeting(const char* model) {
  AQ_REQUIRE_SHARED_MODEL(path, model);
  aq::Pipeline p;
  p.loadFile(path);
  aq::RemeshOptions options;
  options.target_vertices = 2000;
  p.remesh(options);
  const int dense = p.eliminationSequence().vertex_count.front();
  int reached = 0, budgets = 0;
  ASSERT_GT(dense, 4000) << model;
  for (int target : {300, 500, 800, 1200, 1600, 2000, 3000, dense}) {
    p.retarget(target, false);
    const std::string what = std::string(model) + " @" + std::to_string(target);
    expectSameTopologyAsInput(p, what);
    // Whole lines are removed, and on a CAD part one line can hold hundreds
    // of nodes: a budget is met within 5 % or the statistics say why not.
    // Far below the bucket (300 of 8000 dense vertices) the lines left are
    // long and every removal would let a cell wrap around a part of the
    // model: the count stays above the budget, and says so.
    const auto& out = p.statistics().output;
    if (out.target_reached) {
      EXPECT_NEAR(out.vertices, target, 0.05 * target) << what;
      EXPECT_TRUE(out.note.empty()) << what;
    } else {
      EXPECT_FALSE(out.note.empty()) << what;
      if (target >= 800)
        EXPECT_NEAR(out.vertices, target, 0.10 * target) << what << ": " << out.note;
      else
        EXPECT_LT(out.vertices, 2 * target) << what << ": " << out.note;
    }
    reached += out.target_reached;
    ++budgets;
    // Few vertices leave the field's singularities a larger share of the faces.
    EXPECT_GE(quadFraction(p), target >= 800 ? 0.85 : 0.7) << what;
  }
  std::printf("%s: %d of %d budgets within 5 %%\n", model, reached, budgets);
  EXPECT_GE(reached, budgets - 3) << model;
}

}  // namespace

// One test per model: ctest runs them side by side.
TEST(AnisotropicPipeline, ValidForEveryBudgetByRetargetingFandisk) {
  expectValidForEveryBudgetByRetargeting("fandisk.obj");
}
TEST(AnisotropicPipeline, ValidForEveryBudgetByRetargetingRockerArm) {
  expectValidForEveryBudgetByRetargeting("rocker-arm.obj");
}
TEST(AnisotropicPipeline, ValidForEveryBudgetByRetargetingSpot) {
  expectValidForEveryBudgetByRetargeting("spot.obj");
}

namespace {

// Remeshes `path` at `from` vertices then retargets to `to`, and remeshes
// *fresh at `to`: a retarget within the bucket must give the fresh run's mesh.
void expectRetargetEqualsFreshRun(const std::string& path, int from, int to, aq::Pipeline* fresh) {
  ASSERT_EQ(aq::denseBucket(from), aq::denseBucket(to));
  aq::Pipeline retargeted;
  retargeted.loadFile(path);
  fresh->loadFile(path);
  aq::RemeshOptions options;
  options.target_vertices = from;
  retargeted.remesh(options);
  retargeted.retarget(to);
  options.target_vertices = to;
  fresh->remesh(options);
  const aq::PolygonMesh& a = retargeted.result();
  const aq::PolygonMesh& b = fresh->result();
  ASSERT_EQ(a.numVertices(), b.numVertices());
  ASSERT_EQ(a.indices, b.indices);
  ASSERT_EQ(a.offsets, b.offsets);
  for (int v = 0; v < a.numVertices(); ++v) ASSERT_EQ(a.positions[v], b.positions[v]);
  EXPECT_EQ(retargeted.statistics().error.rms, fresh->statistics().error.rms);
}

}  // namespace

TEST(AnisotropicPipeline, RetargetEqualsFreshRun) {
  AQ_REQUIRE_SHARED_MODEL(path, "rocker-arm.obj");
  aq::Pipeline fresh;
  expectRetargetEqualsFreshRun(path, 1500, 1100, &fresh);
}

// A low budget on a scan with holes: the dense lines are sized for the
// bucket of 512, a retarget within it gives the fresh run's mesh.
TEST(AnisotropicPipeline, LowBudgetOnAHoledScanIsReached) {
  AQ_REQUIRE_SHARED_MODEL(path, "stanford-bunny.obj");
  aq::Pipeline fresh;
  expectRetargetEqualsFreshRun(path, 400, 500, &fresh);
  expectSameTopologyAsInput(fresh, "bunny @500");
  const auto& out = fresh.statistics().output;
  EXPECT_NEAR(out.vertices, 500, 50) << out.note;
  EXPECT_GE(quadFraction(fresh), 0.7);
  EXPECT_LT(fresh.statistics().error.rms, 0.01);
}

// A retarget to another bucket's budget is a fresh run.
TEST(AnisotropicPipeline, RetargetToAnotherBucketIsAFreshRun) {
  const aq::TriangleMesh shape = aq::shapes::ellipsoid(1.0, 0.7, 0.4, 4);
  aq::Pipeline retargeted, fresh;
  retargeted.loadSoup(shape, "ellipsoid");
  fresh.loadSoup(shape, "ellipsoid");
  aq::RemeshOptions options;
  options.target_vertices = 1500;
  ASSERT_NE(aq::denseBucket(1500), aq::denseBucket(400));
  retargeted.remesh(options);
  retargeted.retarget(400);
  options.target_vertices = 400;
  fresh.remesh(options);
  EXPECT_EQ(retargeted.result().indices, fresh.result().indices);
  EXPECT_EQ(retargeted.result().positions, fresh.result().positions);
  EXPECT_EQ(retargeted.statistics().output.target_vertices, 400);
}

// RemeshOptions::quality sets the metrics' sampling only: the same mesh, the
// same figures within sampling noise.
TEST(AnisotropicPipeline, MetricSamplingChangesFiguresNotTheMesh) {
  const aq::TriangleMesh shape = aq::shapes::ellipsoid(1.0, 0.7, 0.4, 4);
  aq::Pipeline coarse, fine;
  coarse.loadSoup(shape, "ellipsoid");
  fine.loadSoup(shape, "ellipsoid");
  aq::RemeshOptions options;
  options.target_vertices = 700;
  fine.remesh(options);
  options.quality.distance.samples_per_side = 500;
  coarse.remesh(options);
  ASSERT_EQ(coarse.result().indices, fine.result().indices);
  ASSERT_EQ(coarse.result().positions, fine.result().positions);
  const double a = coarse.statistics().error.rms, b = fine.statistics().error.rms;
  EXPECT_NE(a, b);
  EXPECT_NEAR(a, b, 0.2 * b);
}

TEST(AnisotropicPipeline, RetargetWithoutMetricsThenMeasure) {
  // The slider's fast path: same mesh, metrics pending, then measured on demand.
  aq::Pipeline fast, full;
  const aq::TriangleMesh shape = aq::shapes::ellipsoid(1.0, 0.7, 0.4, 4);
  fast.loadSoup(shape, "ellipsoid");
  full.loadSoup(shape, "ellipsoid");
  aq::RemeshOptions options;
  options.target_vertices = 700;
  fast.remesh(options);
  full.remesh(options);
  ASSERT_GT(fast.statistics().error.rms, 0.0);
  fast.retarget(500, false);
  full.retarget(500, true);
  ASSERT_EQ(fast.result().indices, full.result().indices);
  ASSERT_EQ(fast.result().offsets, full.result().offsets);
  const aq::Statistics& pending = fast.statistics();
  EXPECT_TRUE(pending.metrics_pending);
  EXPECT_FALSE(full.statistics().metrics_pending);
  EXPECT_EQ(pending.error.rms, 0.0);
  EXPECT_EQ(pending.error.hausdorff, 0.0);
  EXPECT_EQ(pending.quality.alignment_deg, 0.0);
  EXPECT_EQ(pending.timings_ms.count("metrics"), 0u);
  EXPECT_NE(pending.toJson().find("\"metrics_pending\": true"), std::string::npos);
  // Mesh quality counts are filled on the fast path and agree with the full one.
  EXPECT_GT(pending.quality.quad_fraction, 0.5);
  EXPECT_EQ(pending.quality.quad_fraction, full.statistics().quality.quad_fraction);
  EXPECT_EQ(pending.quality.irregular_vertices, full.statistics().quality.irregular_vertices);
  fast.measure();
  EXPECT_FALSE(fast.statistics().metrics_pending);
  EXPECT_EQ(fast.statistics().error.rms, full.statistics().error.rms);
  EXPECT_EQ(fast.statistics().quality.alignment_deg, full.statistics().quality.alignment_deg);
  EXPECT_GT(fast.statistics().timings_ms.at("metrics"), 0.0);
}

TEST(AnisotropicPipeline, MeasureBeforeRemeshIsAClearError) {
  aq::Pipeline p;
  EXPECT_THROW(p.measure(), aq::InvalidInputError);
  p.loadSoup(aq::shapes::icosphere(2), "sphere");
  EXPECT_THROW(p.measure(), aq::InvalidInputError);
}

TEST(AnisotropicPipeline, KeptAndRemovedLinesArePartitioned) {
  aq::Pipeline p;
  p.loadSoup(aq::shapes::ellipsoid(1.0, 0.7, 0.4, 4), "ellipsoid");
  aq::RemeshOptions options;
  options.target_vertices = 400;
  p.remesh(options);
  expectSameTopologyAsInput(p, "ellipsoid");
  size_t kept = 0, removed = 0;
  for (const aq::PolylineGroup& g : p.linePolylines())
    (g.name.find("removed") != std::string::npos ? removed : kept) += g.polylines.size();
  // The exported groups hold every drawable interior line once, by its mask state.
  size_t mask_kept = 0, mask_removed = 0, all_removed = 0;
  const aq::LineGraph& graph = p.denseLines();
  for (size_t l = 0; l < graph.lines.size(); ++l) {
    all_removed += !p.keptLines()[l];
    if (graph.lines[l].family < 0 || graph.lines[l].points.size() < 2) continue;
    (p.keptLines()[l] ? mask_kept : mask_removed) += 1;
  }
  EXPECT_EQ(removed, mask_removed);
  EXPECT_EQ(kept, mask_kept);
  EXPECT_EQ(static_cast<int>(all_removed), p.statistics().eliminated_lines);
  EXPECT_GT(kept, 0u);
  EXPECT_GT(removed, 0u);
}

TEST(AnisotropicPipeline, APartNoLineReachesIsAQuadNotATriangle) {
  // A sphere and, beside it, three small triangular plates (sharp corners,
  // finely triangulated) far smaller than a cell: no line reaches them, so
  // each is one face, its boundary with a fourth corner halfway along its
  // longest side: a quad.
  aq::TriangleMesh mesh = aq::shapes::icosphere(3);
  for (int plate = 0; plate < 3; ++plate) {
    aq::TriangleMesh tri = aq::shapes::subdivide(aq::shapes::subdivide([] {
      aq::TriangleMesh t;
      t.positions = {{0, 0, 0}, {0.06, 0, 0}, {0.02, 0.05, 0}};
      t.triangles = {{0, 1, 2}};
      return t;
    }()));
    const int base = mesh.numVertices();
    for (const aq::Vec3& q : tri.positions)
      mesh.positions.push_back(q + aq::Vec3(2.0 + plate, 0, 0));
    for (const auto& t : tri.triangles)
      mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  aq::Pipeline p;
  p.loadSoup(mesh, "sphere and plates");
  aq::RemeshOptions options;
  options.target_vertices = 300;
  p.remesh(options);
  expectSameTopologyAsInput(p, "sphere and plates");
  const aq::PolygonMesh& out = p.result();
  int plate_faces = 0, plate_quads = 0;
  for (int f = 0; f < out.numFaces(); ++f) {
    if (out.positions[out.face(f)[0]].x() < 1.5) continue;
    ++plate_faces;
    plate_quads += out.faceSize(f) == 4;
  }
  EXPECT_EQ(plate_faces, 3);
  EXPECT_EQ(plate_quads, 3);
}

// The extraction's search reports after every candidate (each an extraction
// with its repairs: up to half a second on a part with many holes), so its
// progress moves and a cancel is seen between candidates.
TEST(AnisotropicPipeline, ExtractionReportsEachCandidateAndCanBeCancelled) {
  std::vector<double> fractions;
  aq::Pipeline p([&](const std::string& stage, double fraction) {
    if (stage == "extraction") fractions.push_back(fraction);
    return true;
  });
  p.loadSoup(aq::shapes::torus(2.0, 0.5, 96, 32), "torus");
  aq::RemeshOptions options;
  options.target_vertices = 600;
  p.remesh(options);
  ASSERT_GE(fractions.size(), 3u);
  EXPECT_EQ(fractions.front(), 0.0);
  EXPECT_EQ(fractions.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  const int inside = static_cast<int>(
      std::count_if(fractions.begin(), fractions.end(), [](double f) { return f > 0 && f < 1; }));
  EXPECT_GE(inside, 1);

  // A cancel answered after the first candidate stops the search there.
  int candidates_seen = 0;
  aq::Pipeline q([&](const std::string& stage, double fraction) {
    const bool candidate = stage == "extraction" && fraction > 0 && fraction < 1;
    candidates_seen += candidate;
    return !candidate;
  });
  q.loadSoup(aq::shapes::torus(2.0, 0.5, 96, 32), "torus");
  EXPECT_THROW(q.remesh(options), aq::CancelledError);
  EXPECT_EQ(candidates_seen, 1);
}
