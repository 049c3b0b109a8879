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
