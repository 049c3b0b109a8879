// The clean stage on tiny hand-made meshes, one per repair.
#include <gtest/gtest.h>

#include "clean.h"
#include "errors.h"
#include "shapes.h"
#include "topology.h"

namespace {

aq::PolygonMeshCheck checkOf(const aq::TriangleMesh& m) { return aq::checkPolygonMesh(aq::toPolygonMesh(m)); }

// Two triangles forming a square, consistently oriented.
aq::TriangleMesh square() {
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

void expectValid(const aq::TriangleMesh& m) {
  const aq::PolygonMeshCheck c = checkOf(m);
  EXPECT_TRUE(c.valid()) << "nonmanifold edges " << c.nonmanifold_edges << ", inconsistent " << c.inconsistent_edges
                         << ", nonmanifold vertices " << c.nonmanifold_vertices << ", degenerate "
                         << c.degenerate_faces;
  EXPECT_NO_THROW(aq::Topology{m});
}

}  // namespace

TEST(Clean, CleanMeshIsUntouched) {
  aq::RepairReport r;
  const aq::TriangleMesh sphere = aq::shapes::icosphere(2);
  const aq::TriangleMesh out = aq::clean(sphere, &r);
  EXPECT_EQ(out.numVertices(), sphere.numVertices());
  EXPECT_EQ(out.triangles, sphere.triangles);
  EXPECT_EQ(r.welded_vertices + r.degenerate_faces + r.duplicate_faces + r.flipped_faces + r.split_vertices, 0);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.boundary_loops, 0);
}

TEST(Clean, WeldsSeamSplitVertices) {
  // The square as a soup: two triangles that share no vertex index (as glTF splits at UV seams).
  aq::TriangleMesh soup;
  soup.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  soup.triangles = {{0, 1, 2}, {3, 4, 5}};
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(soup, &r);
  EXPECT_EQ(r.welded_vertices, 2);
  EXPECT_EQ(out.numVertices(), 4);
  EXPECT_EQ(checkOf(out).boundary_edges, 4);
  EXPECT_EQ(r.boundary_loops, 1);
  expectValid(out);
}

TEST(Clean, WeldToleranceIsRelativeToTheDiagonal) {
  aq::TriangleMesh soup;
  // Second copy of the shared edge is off by 1e-9 of a 1000-unit mesh: welded.
  soup.positions = {{0, 0, 0}, {1000, 0, 0}, {1000, 1000, 0}, {1e-6, 0, 0}, {1000, 1000 + 1e-6, 0}, {0, 1000, 0}};
  soup.triangles = {{0, 1, 2}, {3, 4, 5}};
  aq::RepairReport r;
  EXPECT_EQ(aq::clean(soup, &r).numVertices(), 4);
  EXPECT_EQ(r.welded_vertices, 2);
}

TEST(Clean, DropsZeroAreaAndRepeatedCornerFaces) {
  aq::TriangleMesh m = square();
  m.positions.push_back({0.5, 0, 0});       // collinear with edge 0-1
  m.triangles.push_back({0, 1, 4});        // zero area
  m.triangles.push_back({2, 2, 3});        // repeated corner
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_EQ(r.degenerate_faces, 2);
  EXPECT_EQ(out.numFaces(), 2);
  EXPECT_EQ(out.numVertices(), 4);  // the collinear vertex is no longer referenced
  expectValid(out);
}

TEST(Clean, DropsDuplicateFaces) {
  aq::TriangleMesh m = square();
  m.triangles.push_back({1, 2, 0});  // same face, rotated corners
  m.triangles.push_back({0, 3, 2});  // same face, opposite orientation
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_EQ(r.duplicate_faces, 2);
  EXPECT_EQ(out.numFaces(), 2);
  expectValid(out);
}

TEST(Clean, FlipsInconsistentFace) {
  aq::TriangleMesh sphere = aq::shapes::icosphere(1);
  std::swap(sphere.triangles[7][1], sphere.triangles[7][2]);
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(sphere, &r);
  EXPECT_EQ(r.flipped_faces, 1);
  expectValid(out);
  EXPECT_EQ(out.triangles, aq::shapes::icosphere(1).triangles);
}

TEST(Clean, InsideOutClosedMeshFacesOutward) {
  aq::TriangleMesh sphere = aq::shapes::icosphere(1);
  for (auto& t : sphere.triangles) std::swap(t[1], t[2]);
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(sphere, &r);
  EXPECT_EQ(r.flipped_faces, sphere.numFaces());
  EXPECT_EQ(out.triangles, aq::shapes::icosphere(1).triangles);
}

TEST(Clean, SplitsBowTieVertex) {
  // Two triangles touching at vertex 0 only.
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_EQ(checkOf(m).nonmanifold_vertices, 1);
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_EQ(r.split_vertices, 1);
  EXPECT_EQ(out.numVertices(), 6);
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(r.boundary_loops, 2);
  expectValid(out);
}

TEST(Clean, SplitsThreeFacesOnOneEdge) {
  // A fin: three triangles share edge 0-1.
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_EQ(checkOf(m).nonmanifold_edges, 1);
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_EQ(r.nonmanifold_edges, 1);
  EXPECT_EQ(out.numFaces() + r.nonmanifold_faces_dropped, 3);
  EXPECT_GE(r.split_vertices + r.nonmanifold_faces_dropped, 1);
  expectValid(out);
}

TEST(Clean, FiveFacesOnOneEdge) {
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}};
  for (int i = 0; i < 5; ++i) {
    const double a = 2 * M_PI * i / 5;
    m.positions.push_back({0.5, std::cos(a), std::sin(a)});
    m.triangles.push_back({i % 2 ? 0 : 1, i % 2 ? 1 : 0, 2 + i});
  }
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_EQ(r.nonmanifold_edges, 1);
  expectValid(out);
  EXPECT_EQ(out.numFaces() + r.nonmanifold_faces_dropped, 5);
}

TEST(Clean, TwoCubesSharingAnEdge) {
  // Two closed boxes glued along one edge (4 faces on that edge).
  aq::TriangleMesh m;
  auto addBox = [&m](const aq::Vec3& o) {
    const int base = m.numVertices();
    for (int i = 0; i < 8; ++i) m.positions.push_back(o + aq::Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      m.triangles.push_back({base + q[0], base + q[1], base + q[2]});
      m.triangles.push_back({base + q[0], base + q[2], base + q[3]});
    }
  };
  addBox({0, 0, 0});
  addBox({1, 1, 0});  // shares the vertical edge x=1,y=1
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_GE(r.welded_vertices, 2);
  EXPECT_GE(r.nonmanifold_edges, 1);
  expectValid(out);
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(r.nonmanifold_faces_dropped, 0);
}

TEST(Clean, RemovesUnreferencedVertices) {
  aq::TriangleMesh m = square();
  m.positions.push_back({100, 100, 100});  // stray point must not affect the diagonal either
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  EXPECT_EQ(r.unreferenced_vertices, 1);
  EXPECT_EQ(out.numVertices(), 4);
}

TEST(Clean, MobiusStripIsCutToOrientable) {
  // A Möbius band of 6 quads: not orientable, so clean must cut it somewhere.
  aq::TriangleMesh m;
  const int n = 6;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    for (int s : {-1, 1}) {
      const double w = 0.3 * s;
      m.positions.push_back({(1 + w * std::cos(t / 2)) * std::cos(t), (1 + w * std::cos(t / 2)) * std::sin(t),
                             w * std::sin(t / 2)});
    }
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * i + 1;
    const int c = i + 1 < n ? 2 * (i + 1) : 1, d = i + 1 < n ? 2 * (i + 1) + 1 : 0;  // twist at the seam
    m.triangles.push_back({a, c, d});
    m.triangles.push_back({a, d, b});
  }
  aq::RepairReport r;
  const aq::TriangleMesh out = aq::clean(m, &r);
  expectValid(out);
  EXPECT_EQ(out.numFaces(), 2 * n);
}

TEST(Clean, RejectsHopelessInput) {
  aq::TriangleMesh nan = square();
  nan.positions[0].x() = std::nan("");
  EXPECT_THROW(aq::clean(nan), aq::InvalidInputError);
  aq::TriangleMesh point;
  point.positions = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  point.triangles = {{0, 1, 2}};
  EXPECT_THROW(aq::clean(point), aq::InvalidInputError);
  aq::TriangleMesh out_of_range = square();
  out_of_range.triangles.push_back({0, 1, 7});
  EXPECT_THROW(aq::clean(out_of_range), aq::InvalidInputError);
}

TEST(Clean, TinyAndHugeCoordinates) {
  for (double scale : {1e-30, 1e30}) {
    aq::TriangleMesh sphere = aq::shapes::icosphere(2);
    for (auto& p : sphere.positions) p *= scale;
    aq::RepairReport r;
    const aq::TriangleMesh out = aq::clean(sphere, &r);
    EXPECT_EQ(out.numFaces(), sphere.numFaces()) << scale;
    EXPECT_EQ(r.welded_vertices, 0) << scale;
  }
}

// Found by fuzz_obj: a stray vertex far away overflowed the weld grid.
TEST(Clean, FarUnreferencedVertexDoesNotBreakWelding) {
  aq::TriangleMesh m = square();
  m.positions.push_back({5e65, -3e64, 1e66});
  aq::RepairReport r;
  EXPECT_EQ(aq::clean(m, &r).numVertices(), 4);
  EXPECT_EQ(r.unreferenced_vertices, 1);
}
