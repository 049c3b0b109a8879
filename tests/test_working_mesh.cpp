// The working mesh (working_mesh.h): long edges split on the input surface,
// slivers of flat regions flipped away, the topology and the shape kept.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "aabb_tree.h"
#include "errors.h"
#include "shapes.h"
#include "topology.h"
#include "working_mesh.h"

namespace aq {
namespace {

double minAngleDeg(const TriangleMesh& m) {
  double best = 180;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const Vec3 u = m.positions[t[(k + 1) % 3]] - m.positions[t[k]];
      const Vec3 v = m.positions[t[(k + 2) % 3]] - m.positions[t[k]];
      best = std::min(best, std::atan2(u.cross(v).norm(), u.dot(v)) * 180 / 3.14159265358979);
    }
  return best;
}

Vec3 faceNormal(const TriangleMesh& m, int f) {
  const auto& t = m.triangles[f];
  return (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
}

// Same components, Euler characteristic and boundary loops; consistently
// oriented (Topology accepts it) and every face facing like its origin.
void expectSameSurface(const TriangleMesh& input, const WorkingMesh& w) {
  const PolygonMeshCheck a = checkPolygonMesh(toPolygonMesh(input));
  const PolygonMeshCheck b = checkPolygonMesh(toPolygonMesh(w.mesh));
  EXPECT_TRUE(b.valid());
  EXPECT_EQ(b.euler_characteristic, a.euler_characteristic);
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
  EXPECT_NO_THROW(Topology{w.mesh});
  ASSERT_EQ(static_cast<int>(w.face_origin.size()), w.mesh.numFaces());
  for (int f = 0; f < w.mesh.numFaces(); ++f) {
    ASSERT_GE(w.face_origin[f], 0);
    ASSERT_LT(w.face_origin[f], input.numFaces());
    EXPECT_GT(faceNormal(w.mesh, f).dot(faceNormal(input, w.face_origin[f])), 0.0) << "face " << f;
  }
  EXPECT_NEAR(surfaceArea(w.mesh), surfaceArea(input), 1e-9 * surfaceArea(input));
  // Each component's faces come from one input component, and no two from the same.
  const Topology in_topo(input), w_topo(w.mesh);
  std::vector<std::set<int>> origin_components(w_topo.numComponents());
  for (int f = 0; f < w.mesh.numFaces(); ++f)
    origin_components[w_topo.faceComponent()[f]].insert(in_topo.faceComponent()[w.face_origin[f]]);
  std::set<int> seen;
  for (const auto& c : origin_components) {
    EXPECT_EQ(c.size(), 1u) << "a working component's faces come from several input components";
    if (!c.empty()) {
      EXPECT_TRUE(seen.insert(*c.begin()).second) << "two working components on one input one";
    }
  }
  // Every vertex lies on the input surface, and every face's centroid lies on its origin face
  // (up to the rounding of a point location).
  const AabbTree tree(input);
  const double tolerance = 1e-10 * boundingBox(input.positions).diagonal();
  for (const Vec3& p : w.mesh.positions) EXPECT_LT(tree.closestPoint(p).distance(), tolerance);
  for (int f = 0; f < w.mesh.numFaces(); ++f) {
    const auto& t = w.mesh.triangles[f];
    const Vec3 c = (w.mesh.positions[t[0]] + w.mesh.positions[t[1]] + w.mesh.positions[t[2]]) / 3.0;
    const auto& o = input.triangles[w.face_origin[f]];
    const Vec3 q = closestPointOnTriangle(c, input.positions[o[0]], input.positions[o[1]],
                                          input.positions[o[2]]);
    EXPECT_LT((q - c).norm(), tolerance) << "face " << f << " outside its origin";
  }
}

TEST(WorkingMesh, SplitsEveryEdgeAboveTheBoundOfASquare) {
  TriangleMesh square;
  square.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  WorkingMeshOptions o;
  o.max_edge = 0.05;
  const WorkingMesh w = refineLongEdges(square, Topology(square), o);
  EXPECT_TRUE(w.resolved);
  EXPECT_LE(w.longest_edge, 0.05);
  EXPECT_GT(w.longest_edge, 0.025);  // no more splitting than the bound needs
  // An equilateral mesh of edge 0.05 has ~920 triangles; bisection overshoots by < 4×.
  EXPECT_LT(w.mesh.numFaces(), 4 * 920);
  EXPECT_GT(minAngleDeg(w.mesh), 25.0);
  expectSameSurface(square, w);
}

TEST(WorkingMesh, NeedlesOfAFlatStripBecomeAZigzagNotAFan) {
  // A 10 × 0.01 strip of two triangles (angles of 0.06°), as CAD exports it.
  TriangleMesh strip;
  strip.positions = {{0, 0, 0}, {10, 0, 0}, {10, 0.01, 0}, {0, 0.01, 0}};
  strip.triangles = {{0, 1, 2}, {0, 2, 3}};
  WorkingMeshOptions o;
  o.max_edge = 0.05;
  const WorkingMesh w = refineLongEdges(strip, Topology(strip), o);
  EXPECT_TRUE(w.resolved);
  EXPECT_LE(w.longest_edge, 0.05);
  // Two triangles per 0.05 step at least (400), and a bounded overshoot
  // (plain bisection shatters into ~3ⁿ caps: 13 000 here).
  EXPECT_GE(w.mesh.numFaces(), 400);
  EXPECT_LT(w.mesh.numFaces(), 1600);
  // Ten times the input's smallest angle (0.06°): a few midpoints of the
  // first diagonal stay close to the sides near the ends.
  EXPECT_GT(minAngleDeg(w.mesh), 0.6);
  expectSameSurface(strip, w);
}

// Parts of an assembly touch along coincident walls (regr01.obj: a block in
// a plate's hole). A face that a flip makes is located again on the input,
// and was once given the other part's coincident face: the two parts then
// shared faces in every later stage, and at 1000-2000 vertices the plate,
// the block and a fin all came back as their own triangles.
TEST(WorkingMesh, FlippedFacesStayOnTheirOwnPartWhereTwoPartsCoincide) {
  TriangleMesh strips;  // two coplanar 10 × 0.01 strips, one inside the other's span
  strips.positions = {{0, 0, 0},   {10, 0, 0},  {10, 0.01, 0},  {0, 0.01, 0},
                      {0.5, 0, 0}, {9.5, 0, 0}, {9.5, 0.01, 0}, {0.5, 0.01, 0}};
  strips.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}};
  WorkingMeshOptions o;
  o.max_edge = 0.05;
  const WorkingMesh w = refineLongEdges(strips, Topology(strips), o);
  EXPECT_TRUE(w.resolved);
  expectSameSurface(strips, w);
}

TEST(WorkingMesh, CurvedSurfaceKeepsItsShapeAndTopology) {
  for (const TriangleMesh& m :
       {shapes::torus(1.0, 0.3, 12, 6), shapes::cylinder(0.5, 2.0, 8, 2), shapes::icosphere(1)}) {
    WorkingMeshOptions o;
    o.max_edge = 0.1;
    const WorkingMesh w = refineLongEdges(m, Topology(m), o);
    EXPECT_TRUE(w.resolved);
    EXPECT_LE(w.longest_edge, 0.1);
    EXPECT_GT(w.mesh.numFaces(), 4 * m.numFaces());
    expectSameSurface(m, w);
  }
}

TEST(WorkingMesh, CreaseEdgesAreNeverFlipped) {
  // A folded pair of long triangles: the fold must stay where it is.
  TriangleMesh fold;
  fold.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, 0.05, 0.2}, {0.5, 0.05, -0.2}};
  fold.triangles = {{0, 1, 2}, {1, 0, 3}};
  WorkingMeshOptions o;
  o.max_edge = 0.1;
  const WorkingMesh w = refineLongEdges(fold, Topology(fold), o);
  expectSameSurface(fold, w);
}

TEST(WorkingMesh, StopsAtTheFaceBudgetAndSaysSo) {
  TriangleMesh square;
  square.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  WorkingMeshOptions o;
  o.max_edge = 0.001;
  o.max_faces = 5000;
  const WorkingMesh w = refineLongEdges(square, Topology(square), o);
  EXPECT_FALSE(w.resolved);
  EXPECT_LE(w.mesh.numFaces(), 5000);
  expectSameSurface(square, w);
}

TEST(WorkingMesh, NoBoundKeepsTheInputAndBadOptionsThrow) {
  const TriangleMesh m = shapes::icosphere(1);
  const WorkingMesh w = refineLongEdges(m, Topology(m), {});
  EXPECT_EQ(w.mesh.numFaces(), m.numFaces());
  EXPECT_TRUE(w.resolved);
  WorkingMeshOptions bad;
  bad.max_edge = -1;
  EXPECT_THROW(refineLongEdges(m, Topology(m), bad), InvalidInputError);
  EXPECT_THROW(refineLongEdges(shapes::icosphere(0), Topology(m), {}), InvalidInputError);
}

}  // namespace
}  // namespace aq
