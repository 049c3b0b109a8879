// Topology-preserving coarsening (edge_collapse.h): known answers on small meshes.
#include <gtest/gtest.h>

#include <algorithm>

#include "aabb_tree.h"
#include "edge_collapse.h"
#include "shapes.h"
#include "topology.h"

namespace aq {
namespace {

PolygonMeshCheck checkOf(const std::vector<Vec3>& positions,
                         const std::vector<std::array<int, 3>>& tris) {
  PolygonMesh m;
  m.positions = positions;
  for (const auto& t : tris) m.addFace({t[0], t[1], t[2]});
  return checkPolygonMesh(m);
}

TEST(EdgeCollapse, SphereCoarsensToATetrahedronNeverToAPillow) {
  const TriangleMesh sphere = shapes::icosphere(3);
  CollapsibleMesh m(sphere.positions, sphere.triangles);
  m.coarsen(10.0, {});
  const auto tris = m.triangles();
  const PolygonMeshCheck c = checkOf(m.positions(), tris);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 2);
  EXPECT_EQ(c.referenced_vertices, 4);
  EXPECT_EQ(tris.size(), 4u);
}

// Coarsening far past a part's size never removes the part: a lone
// triangle (a disk) stays, as does a strip's last triangle.
TEST(EdgeCollapse, APartNeverVanishes) {
  CollapsibleMesh lone({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  lone.coarsen(10.0, {});
  EXPECT_EQ(lone.triangles().size(), 1u);
  CollapsibleMesh strip({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}},
                        {{0, 1, 2}, {1, 3, 2}, {2, 3, 4}});
  strip.coarsen(10.0, {});
  const auto tris = strip.triangles();
  ASSERT_GE(tris.size(), 1u);
  const PolygonMeshCheck c = checkOf(strip.positions(), tris);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 1);
  EXPECT_EQ(c.boundary_loops, 1);
}

TEST(EdgeCollapse, TorusKeepsItsGenusAndOrientation) {
  const TriangleMesh torus = shapes::torus(1.0, 0.4, 24, 12);
  CollapsibleMesh m(torus.positions, torus.triangles);
  m.coarsen(0.8, {});
  const auto tris = m.triangles();
  const PolygonMeshCheck c = checkOf(m.positions(), tris);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 0);
  EXPECT_EQ(c.inconsistent_edges, 0);
  EXPECT_LT(tris.size(), torus.triangles.size() / 4);
}

TEST(EdgeCollapse, PinnedBorderStaysAndInteriorCoarsens) {
  const TriangleMesh grid = shapes::grid(16);
  std::vector<char> pinned(grid.numVertices(), 0);
  int border = 0;
  for (int v = 0; v < grid.numVertices(); ++v) {
    const Vec3& p = grid.positions[v];
    pinned[v] = p.x() == 0 || p.y() == 0 || p.x() == 1 || p.y() == 1;
    border += pinned[v];
  }
  CollapsibleMesh m(grid.positions, grid.triangles);
  m.coarsen(0.3, pinned);
  const auto tris = m.triangles();
  const PolygonMeshCheck c = checkOf(m.positions(), tris);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 1);
  EXPECT_EQ(c.boundary_loops, 1);
  EXPECT_EQ(c.boundary_edges, border);  // every border vertex kept, so every border edge
  EXPECT_LT(c.referenced_vertices, grid.numVertices() / 2);
  for (int v = 0; v < grid.numVertices(); ++v) {
    if (pinned[v]) {
      EXPECT_EQ(m.resolve(v), v);
    }
  }
}

// A flat square with a needle at its centre: coarsened by length alone the
// needle's tip goes (its edges are shorter than the target); with a bound on
// the deviation it stays, the square is still coarse where it is flat, and
// its points stay near the coarse surface (each collapse checks the point it
// moves against the triangles at that moment; later collapses beside it may
// carry it a little further: 1.35x the bound here).
TEST(EdgeCollapse, ABoundedDeviationKeepsASpikesTip) {
  TriangleMesh grid = shapes::grid(16);
  int tip = -1;
  for (int v = 0; v < grid.numVertices(); ++v)
    if ((grid.positions[v] - Vec3(0.5, 0.5, 0)).norm() < 1e-9) tip = v;
  ASSERT_GE(tip, 0);
  grid.positions[tip].z() = 0.2;
  auto highest = [](const CollapsibleMesh& m) {
    double z = 0;
    for (const auto& t : m.triangles())
      for (int v : t) z = std::max(z, m.positions()[v].z());
    return z;
  };
  CollapsibleMesh unbounded(grid.positions, grid.triangles);
  unbounded.coarsen(0.3, {});
  EXPECT_LT(highest(unbounded), 0.1) << "the needle should go when only lengths count";
  CollapsibleMesh bounded(grid.positions, grid.triangles);
  bounded.coarsen(0.3, {}, 0.02);
  EXPECT_EQ(bounded.resolve(tip), tip);
  EXPECT_DOUBLE_EQ(highest(bounded), 0.2);
  const auto tris = bounded.triangles();
  const PolygonMeshCheck c = checkOf(bounded.positions(), tris);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 1);
  EXPECT_LT(c.referenced_vertices, grid.numVertices() / 3);
  for (const Vec3& p : grid.positions) {
    double nearest = 1e9;
    for (const auto& t : tris)
      nearest = std::min(
          nearest, (closestPointOnTriangle(p, bounded.positions()[t[0]], bounded.positions()[t[1]],
                                           bounded.positions()[t[2]]) -
                    p)
                       .norm());
    EXPECT_LE(nearest, 1.5 * 0.02) << p.transpose();
  }
}

TEST(EdgeCollapse, RefusesWhatWouldBreakTheSurface) {
  // A tetrahedron: every collapse would leave two triangles on three corners.
  TriangleMesh tetra;
  tetra.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  CollapsibleMesh t(tetra.positions, tetra.triangles);
  for (int u = 0; u < 4; ++u)
    for (int v = 0; v < 4; ++v)
      if (u != v) {
        EXPECT_FALSE(t.collapse(u, v)) << u << " into " << v;
      }
  // A flat square of four triangles around a centre: the centre may go into
  // a corner, but a corner may not leave the border (border_only) inwards.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 0}};
  std::vector<std::array<int, 3>> fan = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  CollapsibleMesh square(p, fan);
  EXPECT_FALSE(square.collapse(0, 4)) << "a border vertex moved off the border";
  EXPECT_FALSE(square.collapse(4, 0, true)) << "an interior edge taken as a border edge";
  EXPECT_TRUE(square.collapse(4, 0));
  const PolygonMeshCheck c = checkOf(square.positions(), square.triangles());
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 1);
  EXPECT_EQ(square.triangles().size(), 2u);
  // Moving a vertex across its neighbours turns a triangle over: refused.
  std::vector<Vec3> q = {{0, 0, 0}, {2, 0, 0}, {1, 2, 0}, {1, 0.5, 0}, {1, -3, 0}};
  std::vector<std::array<int, 3>> star = {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {1, 0, 4}};
  CollapsibleMesh folded(q, star);
  EXPECT_FALSE(folded.collapse(3, 4));
}

}  // namespace
}  // namespace aq
