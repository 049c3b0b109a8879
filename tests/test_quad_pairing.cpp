// Triangles paired into quads (quad_pairing.h).
#include <gtest/gtest.h>

#include "quad_pairing.h"
#include "shapes.h"
#include "topology.h"

namespace aq {
namespace {

TEST(QuadPairing, AGridOfTrianglePairsBecomesItsQuads) {
  const TriangleMesh grid = shapes::grid(6);  // 36 quads split into 72 triangles
  const auto faces = pairTrianglesIntoQuads(grid.positions, grid.triangles);
  PolygonMesh m;
  m.positions = grid.positions;
  int quads = 0;
  for (const auto& f : faces) {
    m.addFace(f);
    quads += f.size() == 4;
  }
  EXPECT_EQ(quads, 36);
  EXPECT_EQ(faces.size(), 36u);
  const PolygonMeshCheck c = checkPolygonMesh(m);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 1);
  EXPECT_EQ(c.boundary_edges, 24);  // the border is kept
}

TEST(QuadPairing, FoldsAndSliversStayTriangles) {
  // Two triangles folded by 90° across their edge, and a flat pair whose
  // quad would be a sliver (a corner near 180°).
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, 0, -1}};
  const auto folded = pairTrianglesIntoQuads(p, {{0, 1, 2}, {1, 0, 3}});
  EXPECT_EQ(folded.size(), 2u);
  std::vector<Vec3> q = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.02, 0}, {0.5, -1, 0}};
  const auto sliver = pairTrianglesIntoQuads(q, {{0, 1, 2}, {1, 0, 3}});
  EXPECT_EQ(sliver.size(), 2u);
}

// A triangle with two T-vertices on every side (a 9-gon) has no diagonal
// that cuts off a convex quad: it becomes four quads and one triangle
// around a new point at its centre, oriented like the polygon, with the
// straight corners in the quads' middles.
TEST(PolygonCut, ANineGonWithStraightSidesBecomesQuadsAroundItsCentre) {
  PolygonMesh m;
  const Vec3 a(0, 0, 0), b(3, 0, 0), c(1.5, 2.6, 0);
  std::vector<int> ring;
  for (const auto& [from, to] : {std::pair<Vec3, Vec3>{a, b}, {b, c}, {c, a}})
    for (int k = 0; k < 3; ++k) {
      ring.push_back(m.numVertices());
      m.positions.push_back(from + (to - from) * (k / 3.0));
    }
  m.addFace(ring);
  std::vector<char> flags = {1};
  EXPECT_EQ(cutPolygonsIntoQuads(&m, &flags), 1);
  EXPECT_EQ(m.numVertices(), 10);
  int quads = 0, triangles = 0;
  for (int f = 0; f < m.numFaces(); ++f) {
    quads += m.faceSize(f) == 4;
    triangles += m.faceSize(f) == 3;
  }
  EXPECT_EQ(quads, 4);
  EXPECT_EQ(triangles, 1);
  EXPECT_EQ(flags, std::vector<char>(5, 1));
  const PolygonMeshCheck check = checkPolygonMesh(m);
  EXPECT_TRUE(check.valid());
  EXPECT_EQ(check.euler_characteristic, 1);
  EXPECT_EQ(check.boundary_edges, 9);  // the polygon's sides, unchanged
  for (int f = 0; f < m.numFaces(); ++f) {  // all facing +z, like the polygon
    const int* v = m.face(f);
    Vec3 n = Vec3::Zero();  // the area vector (a quad's middle corner may be straight)
    for (int i = 0; i < m.faceSize(f); ++i)
      n += m.positions[v[i]].cross(m.positions[v[(i + 1) % m.faceSize(f)]]);
    EXPECT_GT(n.z(), 1e-3) << f;
  }
}

// A concave polygon whose centroid lies outside it gets no centre point:
// only cuts along its own diagonals, and a valid disk either way.
TEST(PolygonCut, ACentreOutsideThePolygonIsNeverUsed) {
  PolygonMesh m;
  // A thin "C": the centroid lies outside.
  m.positions = {{0, 0, 0}, {3, 0, 0}, {3, 0.2, 0}, {0.2, 0.2, 0}, {0.2, 2.8, 0},
                 {3, 2.8, 0}, {3, 3, 0}, {0, 3, 0}};
  m.addFace({0, 1, 2, 3, 4, 5, 6, 7});
  cutPolygonsIntoQuads(&m);
  const PolygonMeshCheck check = checkPolygonMesh(m);
  EXPECT_TRUE(check.valid());
  EXPECT_EQ(check.euler_characteristic, 1);
  EXPECT_EQ(m.numVertices(), 8);  // no centre added
}

TEST(QuadPairing, KeepsOrientation) {
  const TriangleMesh sphere = shapes::icosphere(2);
  const auto faces = pairTrianglesIntoQuads(sphere.positions, sphere.triangles);
  PolygonMesh m;
  m.positions = sphere.positions;
  for (const auto& f : faces) m.addFace(f);
  const PolygonMeshCheck c = checkPolygonMesh(m);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.inconsistent_edges, 0);
  EXPECT_EQ(c.euler_characteristic, 2);
  EXPECT_LT(faces.size(), sphere.triangles.size());
}

}  // namespace
}  // namespace aq
