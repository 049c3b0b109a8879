// Triangles paired into quads (quad_pairing.h).
#include <gtest/gtest.h>

#include <algorithm>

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
  EXPECT_EQ(check.boundary_edges, 9);       // the polygon's sides, unchanged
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
  m.positions = {{0, 0, 0},     {3, 0, 0},   {3, 0.2, 0}, {0.2, 0.2, 0},
                 {0.2, 2.8, 0}, {3, 2.8, 0}, {3, 3, 0},   {0, 3, 0}};
  m.addFace({0, 1, 2, 3, 4, 5, 6, 7});
  cutPolygonsIntoQuads(&m);
  const PolygonMeshCheck check = checkPolygonMesh(m);
  EXPECT_TRUE(check.valid());
  EXPECT_EQ(check.euler_characteristic, 1);
  EXPECT_EQ(m.numVertices(), 8);  // no centre added
}

// A pentagon with a T-vertex (a line that ended at its neighbour) beside a
// triangle: joined across their edge they are a hexagon that cuts into two
// squares, where on its own the pentagon is a quad and a triangle.
PolygonMesh pentagonBesideTriangle() {
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {0, 1, 0}};
  m.addFace({0, 1, 2, 4, 5});  // the pentagon, its corner 1 straight
  m.addFace({2, 3, 4});        // the triangle on its diagonal side
  return m;
}

Vec3 areaVector(const PolygonMesh& m, int f) {
  Vec3 n = Vec3::Zero();
  for (int i = 0; i < m.faceSize(f); ++i)
    n += m.positions[m.face(f)[i]].cross(m.positions[m.face(f)[(i + 1) % m.faceSize(f)]]);
  return 0.5 * n;
}

TEST(PolygonCut, ANonStarShapedPolygonIsCutAlongInteriorDiagonals) {
  // A "U" of 12 corners (no point sees all of them, and no four consecutive
  // corners make a good quad) cuts into five quads, every cut inside it.
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {3, 1.5, 0}, {3, 3, 0},
                 {2, 3, 0}, {2, 1, 0}, {1, 1, 0}, {1, 3, 0}, {0, 3, 0},   {0, 1.5, 0}};
  m.addFace({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});
  const Vec3 whole = areaVector(m, 0);
  EXPECT_EQ(cutPolygonsIntoQuads(&m), 1);
  EXPECT_EQ(m.numVertices(), 12);  // diagonals only
  ASSERT_EQ(m.numFaces(), 5);
  Vec3 sum = Vec3::Zero();
  for (int f = 0; f < m.numFaces(); ++f) {
    EXPECT_EQ(m.faceSize(f), 4);
    const Vec3 a = areaVector(m, f);
    EXPECT_GT(a.z(), 0) << f;  // no piece turned over: none reaches outside
    sum += a;
  }
  EXPECT_NEAR((sum - whole).norm(), 0.0, 1e-12);
  const PolygonMeshCheck check = checkPolygonMesh(m);
  EXPECT_TRUE(check.valid());
  EXPECT_EQ(check.euler_characteristic, 1);
}

TEST(PolygonCut, APolygonThatCrossesItselfIsCutWhereItIsNarrowest) {
  // A bow tie of six corners (its sides cross in its own plane) pinched
  // between corners 1 and 4, 1.005 apart where the ways round are 2.9 long.
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0.5, 0}, {2, 0, 0}, {2, 2, 0}, {1, 1.5, 0.1}, {0, 2, 0}};
  m.addFace({0, 1, 2, 5, 4, 3});
  EXPECT_EQ(cutPolygonsIntoQuads(&m), 1);
  EXPECT_EQ(m.numVertices(), 6);
  ASSERT_EQ(m.numFaces(), 2);
  for (int f = 0; f < 2; ++f) {
    ASSERT_EQ(m.faceSize(f), 4);
    const std::vector<int> corners(m.face(f), m.face(f) + 4);
    EXPECT_NE(std::find(corners.begin(), corners.end(), 1), corners.end());
    EXPECT_NE(std::find(corners.begin(), corners.end(), 4), corners.end());
  }
  EXPECT_TRUE(checkPolygonMesh(m).valid());
}

TEST(PolygonCut, ACellThatTouchesItselfIsNotCutAtTheTouch) {
  // Two triangles joined at corner 0, as one cell of six corners (0 twice):
  // the split between the two visits of 0 would make an edge from 0 to 0.
  PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0.1}, {-1, -1, 0.1}};
  m.addFace({0, 1, 2, 0, 3, 4});
  cutPolygonsIntoQuads(&m);
  for (int f = 0; f < m.numFaces(); ++f) {
    std::vector<int> corners(m.face(f), m.face(f) + m.faceSize(f));
    for (int k = 0; k < m.faceSize(f); ++k)
      EXPECT_NE(corners[k], corners[(k + 1) % m.faceSize(f)]) << f;
  }
}

// A comb of `teeth` teeth on a base: 4 teeth + 2 corners, not star-shaped.
PolygonMesh comb(int teeth) {
  PolygonMesh m;
  std::vector<int> ring;
  for (int t = 0; t < teeth; ++t)
    for (const auto& [x, y] :
         {std::pair{0.0, 0.0}, std::pair{0.0, 3.0}, std::pair{0.5, 3.0}, std::pair{0.5, 1.0}}) {
      ring.push_back(m.numVertices());
      m.positions.emplace_back(t + x, y, 0.0);
    }
  std::reverse(ring.begin(), ring.end());  // counter-clockwise
  for (const double x : {double(teeth), 0.0}) {
    ring.insert(ring.begin(), m.numVertices());
    m.positions.emplace_back(x, -1.0, 0.0);
  }
  m.addFace(ring);
  return m;
}

int largestFace(const PolygonMesh& m) {
  int largest = 0;
  for (int f = 0; f < m.numFaces(); ++f) largest = std::max(largest, m.faceSize(f));
  return largest;
}

TEST(PolygonCut, ACombOfTwoHundredCornersIsSplitOneOfSixHundredIsNot) {
  // The split's work grows as the fourth power of the corners (the comb of
  // 202 takes 7 ms): it takes polygons of up to 256 corners.
  PolygonMesh small = comb(50), large = comb(150);
  cutPolygonsIntoQuads(&small);
  cutPolygonsIntoQuads(&large);
  EXPECT_TRUE(checkPolygonMesh(small).valid());
  EXPECT_EQ(small.numVertices(), 202);  // diagonals only
  EXPECT_LE(largestFace(small), 4);
  EXPECT_GT(largestFace(large), 256);
}

TEST(OddPolygonJoin, APentagonAndATriangleBecomeTwoSquares) {
  PolygonMesh m = pentagonBesideTriangle();
  std::vector<char> flags = {1, 1};
  EXPECT_EQ(joinOddPolygons(&m, &flags), 1);
  ASSERT_EQ(m.numFaces(), 2);
  EXPECT_EQ(m.numVertices(), 6);  // no vertex added
  EXPECT_EQ(flags, std::vector<char>(2, 1));
  for (int f = 0; f < m.numFaces(); ++f) {
    ASSERT_EQ(m.faceSize(f), 4);
    EXPECT_NEAR(areaVector(m, f).z(), 1.0, 1e-12) << f;  // unit squares, facing +z
  }
  const PolygonMeshCheck check = checkPolygonMesh(m);
  EXPECT_TRUE(check.valid());
  EXPECT_EQ(check.euler_characteristic, 1);
  EXPECT_EQ(check.boundary_edges, 6);
}

TEST(OddPolygonJoin, FacesWithOtherFlagsOrBadQuadsStay) {
  PolygonMesh m = pentagonBesideTriangle();
  std::vector<char> flags = {0, 1};  // a line cell beside a repaired patch
  EXPECT_EQ(joinOddPolygons(&m, &flags), 0);
  EXPECT_EQ(m.numFaces(), 2);
  // Two triangles whose union is a sliver (a corner near 180°).
  PolygonMesh sliver;
  sliver.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.02, 0}, {0.5, -1, 0}};
  sliver.addFace({0, 1, 2});
  sliver.addFace({1, 0, 3});
  EXPECT_EQ(joinOddPolygons(&sliver), 0);
  EXPECT_EQ(sliver.numFaces(), 2);
  // An even face never joins: a quad beside the triangle.
  PolygonMesh even;
  even.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 1.8, 0}};
  even.addFace({0, 1, 2, 3});
  even.addFace({3, 2, 4});
  EXPECT_EQ(joinOddPolygons(&even), 0);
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
