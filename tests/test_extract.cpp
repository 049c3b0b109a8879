#include <gtest/gtest.h>

#include "clean.h"
#include "errors.h"
#include "extract.h"
#include "io.h"
#include "pgp_test_util.h"
#include "pipeline.h"
#include "shapes.h"
#include "test_util.h"

namespace aq {
namespace {

void expectPureQuadTorus(const test::QuadRun& run) {
  const PolygonMesh& out = run.extraction.mesh;
  EXPECT_TRUE(run.check.valid());
  EXPECT_EQ(run.check.euler_characteristic, 0);
  EXPECT_EQ(run.check.boundary_edges, 0);
  EXPECT_EQ(run.check.components, 1);
  EXPECT_EQ(test::quadFraction(out), 1.0);
  EXPECT_EQ(test::irregularVertices(out), 0);
  for (const DenseLine& l : run.graph.lines) EXPECT_TRUE(l.closed);
}

TEST(Extract, RegularTorusIsPureQuad) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 120, 36);
  const Topology topo(m);
  for (int per : {6, 10})
    expectPureQuadTorus(test::runQuad(m, test::torusField(m, topo), 2 * M_PI * 0.3 / per));
}

TEST(Extract, IrregularTorusIsPureQuad) {
  const TriangleMesh m = test::irregularTorus(1.0, 0.35, 90, 30, 7);
  const Topology topo(m);
  expectPureQuadTorus(test::runQuad(m, test::torusField(m, topo), 0.25));
}

TEST(Extract, SphereIsValidQuadDominant) {
  const TriangleMesh m = shapes::icosphere(4);
  const Topology topo(m);
  for (double spacing : {0.2, 0.1}) {
    const auto run = test::runQuad(m, test::cubeField(m, topo), spacing);
    EXPECT_TRUE(run.check.valid());
    EXPECT_EQ(run.check.euler_characteristic, 2);
    EXPECT_EQ(run.check.boundary_edges, 0);
    EXPECT_EQ(run.check.components, 1);
    EXPECT_GE(test::quadFraction(run.extraction.mesh), 0.9);
  }
}

TEST(Extract, GridKeepsBoundaryAndCorners) {
  const TriangleMesh m = shapes::grid(30);
  const Topology topo(m);
  const CrossField f =
      test::analyticField(m, topo, [](const Vec3&, const Vec3&) { return Vec3(1, 0, 0); });
  const auto run = test::runQuad(m, f, 0.1);
  EXPECT_TRUE(run.check.valid());
  EXPECT_EQ(run.check.euler_characteristic, 1);
  EXPECT_EQ(run.check.boundary_loops, 1);
  EXPECT_EQ(test::quadFraction(run.extraction.mesh), 1.0);
  // The output spans the square: its bounding box is the square's.
  const BoundingBox box = boundingBox(run.extraction.mesh.positions);
  EXPECT_NEAR(box.diagonal(), std::sqrt(2.0), 1e-9);
}

TEST(Extract, RemovingLinesKeepsAValidMesh) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 120, 36);
  const Topology topo(m);
  const auto run = test::runQuad(m, test::torusField(m, topo), 2 * M_PI * 0.3 / 10);
  std::vector<char> keep(run.graph.lines.size(), 1);
  for (size_t l = 0; l < keep.size(); l += 2) keep[l] = 0;  // every other line
  const Extraction e = extractMesh(run.graph, keep);
  const PolygonMeshCheck c = checkPolygonMesh(e.mesh);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 0);
  EXPECT_LT(e.mesh.numVertices(), run.extraction.mesh.numVertices());
  EXPECT_EQ(test::quadFraction(e.mesh), 1.0);
  EXPECT_THROW(extractMesh(run.graph, std::vector<char>(3, 1)), InvalidInputError);
}

}  // namespace
}  // namespace aq

namespace aq {
namespace {

struct ModelCase {
  const char* file;
  bool closed;
};

// Every real model: the uniform remesh is a manifold, consistently oriented
// polygon mesh with the repaired input's topology (no holes), quad-dominant.
class ExtractModels : public ::testing::TestWithParam<ModelCase> {};

TEST_P(ExtractModels, UniformRemeshKeepsTopology) {
  AQ_REQUIRE_SHARED_MODEL(path, GetParam().file);
  Pipeline p;
  p.loadFile(path);
  RemeshOptions o;
  o.mode = RemeshMode::Uniform;
  o.target_vertices = 800;
  p.remesh(o);
  const Statistics& s = p.statistics();
  test::expectSameTopologyAsInput(p, GetParam().file);
  if (GetParam().closed) {
    EXPECT_NEAR(s.output.vertices, 800, 80);
    EXPECT_GE(test::quadFraction(p.result()), 0.9);
  }
  // Open models too: quad-dominant, no component left as input triangles
  // (suzanne and the teapot needed the uniform fallback at coarse budgets).
  EXPECT_GE(test::quadFraction(p.result()), 0.8);
  EXPECT_EQ(s.output.note.find("input triangles"), std::string::npos) << s.output.note;
  EXPECT_GT(s.dense.lines, 0);
  EXPECT_EQ(p.linePolylines().size(), 4u);
}

// Loads `path` and remeshes it in uniform mode to `target` vertices.
void remeshUniform(Pipeline* p, const std::string& path, int target) {
  p->loadFile(path);
  RemeshOptions o;
  o.mode = RemeshMode::Uniform;
  o.target_vertices = target;
  p->remesh(o);
}

// Suzanne at 1000 uniform vertices: small eye holes and thin parts at a
// coarse spacing; cells that do not close are repaired where they are.
TEST(UniformCoarse, SuzanneAt1000IsQuadsWithTheInputTopology) {
  AQ_REQUIRE_SHARED_MODEL(path, "suzanne.obj");
  Pipeline p;
  remeshUniform(&p, path, 1000);
  const Statistics& s = p.statistics();
  test::expectSameTopologyAsInput(p, "suzanne uniform @1000");
  EXPECT_GE(test::quadFraction(p.result()), 0.85);
  EXPECT_NEAR(s.output.vertices, 1000, 100);
  EXPECT_LT(s.error.rms, 0.01);
}

// Two parts sharing no edge: a torus and a tiny one above it, far smaller
// than the spacing (no line crosses it): that part keeps its input
// triangles and the big one its cells.
TEST(ReplaceFailedComponents, APartSmallerThanTheSpacingKeepsItsTriangles) {
  TriangleMesh m = shapes::torus(1.0, 0.3, 90, 30);
  const TriangleMesh tiny = shapes::torus(0.02, 0.006, 12, 6);
  test::append(m, test::translated(tiny, Vec3(0, 0, 2.0)));
  const Topology topo(m);
  ASSERT_EQ(topo.numComponents(), 2);
  const CrossField field = test::torusField(m, topo);
  const test::QuadRun run = test::runQuad(m, field, 2 * M_PI * 0.3 / 6);
  std::vector<int> input_face(m.numFaces());
  for (int f = 0; f < m.numFaces(); ++f) input_face[f] = f;
  Extraction replaced = run.extraction;
  EXPECT_EQ(replaceFailedComponents(m, topo, run.graph, input_face, &replaced), 1);
  const PolygonMeshCheck c = checkPolygonMesh(replaced.mesh);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.components, 2);
  EXPECT_EQ(c.euler_characteristic, 0);
  EXPECT_EQ(replaced.mesh.numVertices(), run.extraction.mesh.numVertices() + tiny.numVertices());
  // Its triangles come paired into quads where they make good ones.
  ASSERT_EQ(replaced.repaired.size(), static_cast<size_t>(replaced.mesh.numFaces()));
  int tiny_triangles = 0;
  for (int f = 0; f < replaced.mesh.numFaces(); ++f)
    if (replaced.repaired[f]) tiny_triangles += replaced.mesh.faceSize(f) - 2;
  EXPECT_EQ(tiny_triangles, tiny.numFaces());
}

// A closed part of less than a few cells' area goes down to a few triangles
// with its topology: an icosahedron of radius 0.6 spacings (edges of 0.63,
// area 3.4 cells) kept its 12 vertices when coarsened to 0.6 of the spacing.
TEST(ReplaceFailedComponents, APartOfAFewCellsIsCoarsenedToAFewTriangles) {
  const double spacing = 2 * M_PI * 0.3 / 6;
  TriangleMesh m = shapes::torus(1.0, 0.3, 90, 30);
  test::append(m, test::translated(shapes::icosphere(0), Vec3(0, 0, 2.0), 0.6 * spacing));
  const Topology topo(m);
  ASSERT_EQ(topo.numComponents(), 2);
  const test::QuadRun run = test::runQuad(m, test::torusField(m, topo), spacing);
  std::vector<int> input_face(m.numFaces());
  for (int f = 0; f < m.numFaces(); ++f) input_face[f] = f;
  Extraction replaced = run.extraction;
  EXPECT_EQ(replaceFailedComponents(m, topo, run.graph, input_face, &replaced, spacing), 1);
  const PolygonMeshCheck c = checkPolygonMesh(replaced.mesh);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.components, 2);
  EXPECT_EQ(c.euler_characteristic, 0 + 2);
  const int own = replaced.mesh.numVertices() - run.extraction.mesh.numVertices();
  EXPECT_GE(own, 4);  // a tetrahedron at least
  EXPECT_LE(own, 8);
  // The icosahedron's own corners.
  for (int v = run.extraction.mesh.numVertices(); v < replaced.mesh.numVertices(); ++v)
    EXPECT_NEAR((replaced.mesh.positions[v] - Vec3(0, 0, 2.0)).norm(), 0.6 * spacing, 1e-9);
}

// A part that spans many cells but that no line set closes (here: one the
// lines never reached) comes back as quads, coarsened to about the spacing,
// with its topology; the cache gives the same replacement without redoing it.
TEST(ReplaceFailedComponents, APartOfManyCellsComesBackAsQuads) {
  TriangleMesh m = shapes::torus(1.0, 0.3, 90, 30);
  const TriangleMesh lost = shapes::torus(0.5, 0.2, 60, 24);
  test::append(m, test::translated(lost, Vec3(0, 0, 3.0)));
  const Topology topo(m);
  ASSERT_EQ(topo.numComponents(), 2);
  const int first_part_faces = shapes::torus(1.0, 0.3, 90, 30).numFaces();
  const TriangleMesh first_part = shapes::torus(1.0, 0.3, 90, 30);
  const Topology first_topo(first_part);
  const CrossField field = test::torusField(first_part, first_topo);
  const test::QuadRun run = test::runQuad(first_part, field, 2 * M_PI * 0.3 / 6);
  std::vector<int> input_face(first_part_faces);
  for (int f = 0; f < first_part_faces; ++f) input_face[f] = f;
  const double spacing = 2 * M_PI * 0.2 / 8;
  PartReplacements cache;
  Extraction replaced = run.extraction;
  EXPECT_EQ(replaceFailedComponents(m, topo, run.graph, input_face, &replaced, spacing, &cache), 1);
  const PolygonMeshCheck c = checkPolygonMesh(replaced.mesh);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.components, 2);
  EXPECT_EQ(c.euler_characteristic, 0);
  int quads = 0, faces = 0;
  for (int f = 0; f < replaced.mesh.numFaces(); ++f)
    if (replaced.repaired[f]) ++faces, quads += replaced.mesh.faceSize(f) == 4;
  EXPECT_GT(faces, 0);
  EXPECT_EQ(quads, faces);
  // About area / spacing² vertices (the torus' area is 4π² R r).
  const int part_vertices = replaced.mesh.numVertices() - run.extraction.mesh.numVertices();
  const double expected = 4 * M_PI * M_PI * 0.5 * 0.2 / (spacing * spacing);
  EXPECT_GT(part_vertices, 0.4 * expected);
  EXPECT_LT(part_vertices, 2.5 * expected);
  EXPECT_EQ(cache.by_edge.at(spacing).made[topo.faceComponent()[first_part_faces]], 1);
  Extraction again = run.extraction;
  replaceFailedComponents(m, topo, run.graph, input_face, &again, spacing, &cache);
  EXPECT_EQ(again.mesh.positions, replaced.mesh.positions);
}

// The teapot at 500 uniform vertices: its spout does not close at the target
// spacing; its cells are repaired where they are, the count stays near.
TEST(UniformThinParts, TeapotAt500IsWithinTenPercent) {
  AQ_REQUIRE_SHARED_MODEL(path, "teapot.obj");
  Pipeline p;
  remeshUniform(&p, path, 500);
  const Statistics& s = p.statistics();
  test::expectSameTopologyAsInput(p, "teapot uniform @500");
  EXPECT_NEAR(s.output.vertices, 500, 50) << s.output.note;
  EXPECT_EQ(s.output.note.find("input triangles"), std::string::npos) << s.output.note;
  EXPECT_GE(test::quadFraction(p.result()), 0.85);
  EXPECT_LT(s.error.rms, 0.006);
  EXPECT_LT(s.error.hausdorff, 0.05);
}

// The bunny at 600 uniform vertices: holes that no line reaches at this
// spacing are repaired locally.
TEST(UniformNearTarget, BunnyAt600IsWithinTenPercent) {
  AQ_REQUIRE_SHARED_MODEL(path, "stanford-bunny.obj");
  Pipeline p;
  remeshUniform(&p, path, 600);
  const Statistics& s = p.statistics();
  test::expectSameTopologyAsInput(p, "bunny uniform @600");
  EXPECT_NEAR(s.output.vertices, 600, 60) << s.output.note;
  EXPECT_EQ(s.output.note.find("input triangles"), std::string::npos) << s.output.note;
  EXPECT_GE(test::quadFraction(p.result()), 0.8);
  EXPECT_LT(s.error.rms, 0.01);
}

INSTANTIATE_TEST_SUITE_P(
    Models, ExtractModels,
    ::testing::Values(ModelCase{"spot.obj", true}, ModelCase{"fandisk.obj", true},
                      ModelCase{"rocker-arm.obj", true}, ModelCase{"cheburashka.obj", true},
                      ModelCase{"stanford-bunny.obj", false}, ModelCase{"teapot.obj", false},
                      ModelCase{"suzanne.obj", false}),
    [](const auto& info) {
      std::string n = info.param.file;
      n = n.substr(0, n.find('.'));
      for (char& ch : n)
        if (ch == '-') ch = '_';
      return n;
    });

// The target vertex count is met within 10 % across the range, and a 1 %
// change of spacing changes the output only a little.
TEST(ExtractTarget, VertexCountTracksTheTarget) {
  const TriangleMesh m = shapes::ellipsoid(1.0, 0.8, 0.6, 4);
  for (int target : {500, 3000}) {
    Pipeline p;
    p.loadSoup(m, "ellipsoid");
    RemeshOptions o;
    o.mode = RemeshMode::Uniform;
    o.target_vertices = target;
    p.remesh(o);
    EXPECT_NEAR(p.statistics().output.vertices, target, 0.1 * target);
    EXPECT_TRUE(checkPolygonMesh(p.result()).valid());
  }
}

TEST(ExtractTarget, SpacingChangeIsSmooth) {
  const TriangleMesh m = shapes::ellipsoid(1.0, 0.8, 0.6, 4);
  int prev = -1;
  for (double spacing : {0.05, 0.0505}) {
    Pipeline p;
    p.loadSoup(m, "ellipsoid");
    RemeshOptions o;
    o.mode = RemeshMode::Uniform;
    o.spacing = spacing;
    p.remesh(o);
    const PolygonMeshCheck c = checkPolygonMesh(p.result());
    EXPECT_TRUE(c.valid());
    EXPECT_EQ(c.euler_characteristic, 2);
    const int v = p.statistics().output.vertices;
    if (prev > 0) {
      EXPECT_NEAR(v, prev, 0.06 * prev);
    }
    prev = v;
  }
}

}  // namespace
}  // namespace aq

namespace aq {
namespace {

// The two ways of resolving a period finer than the mesh, and the multigrid
// eigensolver, all give the pure-quad torus.
TEST(ExtractSolvers, RefinementMultiplierAndMultigridAgreeOnTorus) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 60, 18);  // coarse: period < 3 edges
  const Topology topo(m);
  const CrossField f = test::torusField(m, topo);
  const double spacing = 2 * M_PI * 0.3 / 10;
  for (int variant = 0; variant < 3; ++variant) {
    DenseLinesOptions o;
    o.refine = variant == 1;
    o.pgp.multigrid_min_vertices = variant == 2 ? 500 : 0;
    DenseLineBuilder builder(m, topo, f, o);
    const DenseLines d = builder.build(spacing);
    if (variant == 1) {
      EXPECT_GE(d.refinement_levels, 1);
    } else {
      EXPECT_GE(d.frequency_multiplier, 2);
    }
    EXPECT_EQ(d.param.numSingularFaces(), 0) << variant;
    const Extraction e = extractMesh(d.graph);
    const PolygonMeshCheck c = checkPolygonMesh(e.mesh);
    EXPECT_TRUE(c.valid());
    EXPECT_EQ(c.euler_characteristic, 0);
    EXPECT_EQ(test::quadFraction(e.mesh), 1.0) << variant;
  }
}

}  // namespace
}  // namespace aq
