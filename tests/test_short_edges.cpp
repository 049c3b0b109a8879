// Short cell sides collapsed where that makes quads (short_edges.h).
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "quad_pairing.h"
#include "shapes.h"
#include "short_edges.h"
#include "topology.h"

namespace aq {
namespace {

PolygonMesh polygons(std::vector<Vec3> positions, const std::vector<std::vector<int>>& faces) {
  PolygonMesh m;
  m.positions = std::move(positions);
  for (const auto& f : faces) m.addFace(f);
  return m;
}

int countSize(const PolygonMesh& m, int size) {
  int n = 0;
  for (int f = 0; f < m.numFaces(); ++f) n += m.faceSize(f) == size;
  return n;
}

void expectSameTopology(const PolygonMesh& before, const PolygonMesh& after) {
  const PolygonMeshCheck a = checkPolygonMesh(before), b = checkPolygonMesh(after);
  EXPECT_TRUE(b.valid());
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.euler_characteristic, a.euler_characteristic);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
}

ShortEdgeOptions upTo(double length) {
  ShortEdgeOptions o;
  o.max_length = length;
  return o;
}

TEST(ShortEdges, ABorderPentagonWithATinySideBecomesAQuadAndItsCornerStays) {
  // Two unit squares; the left one has a line end 0.02 beside its corner.
  const PolygonMesh before =
      polygons({{0, 0, 0}, {0.02, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {0, 1, 0}},
               {{0, 1, 2, 5, 6}, {2, 3, 4, 5}});
  PolygonMesh m = before;
  std::vector<char> flags = {1, 0};
  std::vector<int> map;
  EXPECT_EQ(collapseShortEdges(&m, &flags, upTo(0.1), {}, &map), 1);
  EXPECT_EQ(countSize(m, 4), 2);
  EXPECT_EQ(m.numVertices(), 6);
  expectSameTopology(before, m);
  EXPECT_EQ(map[1], -1);  // the line end went into the corner
  ASSERT_GE(map[0], 0);
  EXPECT_EQ(m.positions[map[0]], Vec3(0, 0, 0));
  EXPECT_EQ(flags, (std::vector<char>{1, 0}));
}

TEST(ShortEdges, TwoPentagonsAcrossATinyInteriorSideBecomeTwoQuads) {
  // The side from the border point a to b just above it: b goes onto a.
  const PolygonMesh before = polygons({{0, 0, 0},
                                       {1, 0, 0},     // a
                                       {1, 0.02, 0},  // b
                                       {1, 1, 0},
                                       {0, 1, 0},
                                       {2, 0, 0},
                                       {2, 1, 0}},
                                      {{0, 1, 2, 3, 4}, {1, 5, 6, 3, 2}});
  PolygonMesh m = before;
  std::vector<char> flags;
  EXPECT_EQ(collapseShortEdges(&m, &flags, upTo(0.1)), 1);
  EXPECT_EQ(countSize(m, 4), 2);
  EXPECT_EQ(m.numFaces(), 2);
  expectSameTopology(before, m);
  for (const Vec3& p : m.positions) EXPECT_NE(p, Vec3(1, 0.02, 0));
}

TEST(ShortEdges, ASliverTriangleGoesAndItsNeighboursCloseOverIt) {
  // A quad strip whose middle has a sliver triangle (1,0)-(1.03,0)-(1,1):
  // the border side (1,0)-(1.03,0) collapses and the triangle goes.
  const PolygonMesh before =
      polygons({{0, 0, 0}, {1, 0, 0}, {1.03, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {0, 1, 0}},
               {{0, 1, 5, 6}, {1, 2, 5}, {2, 3, 4, 5}});
  PolygonMesh m = before;
  std::vector<char> flags;
  EXPECT_EQ(collapseShortEdges(&m, &flags, upTo(0.1)), 1);
  EXPECT_EQ(m.numFaces(), 2);
  EXPECT_EQ(countSize(m, 4), 2);
  expectSameTopology(before, m);
}

TEST(ShortEdges, QuadsAndClosedTinyPartsAreLeftAlone) {
  // A grid of quads has nothing to gain; a tetrahedron of short edges would
  // fold into a pillow of two triangles and vanish; a lone triangle would
  // lose its border loop.
  const TriangleMesh grid = shapes::grid(4);
  PolygonMesh quads;
  quads.positions = grid.positions;
  for (size_t t = 0; t + 1 < grid.triangles.size(); t += 2) {
    const auto& a = grid.triangles[t];
    const auto& b = grid.triangles[t + 1];
    std::vector<int> face(a.begin(), a.end());
    for (int v : b)
      if (std::find(face.begin(), face.end(), v) == face.end()) {
        // b's corner off the diagonal goes between a's two diagonal corners.
        for (size_t k = 0; k < 3; ++k)
          if (std::find(b.begin(), b.end(), face[k]) != b.end() &&
              std::find(b.begin(), b.end(), face[(k + 1) % 3]) != b.end()) {
            face.insert(face.begin() + static_cast<long>(k) + 1, v);
            break;
          }
      }
    quads.addFace(face);
  }
  ASSERT_EQ(countSize(quads, 4), 16);
  PolygonMesh m = quads;
  std::vector<char> flags;
  EXPECT_EQ(collapseShortEdges(&m, &flags, upTo(10.0)), 0);

  const PolygonMesh tetra = polygons({{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0, 0, 0.01}},
                                     {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}});
  m = tetra;
  EXPECT_EQ(collapseShortEdges(&m, &flags, upTo(1.0)), 0);
  expectSameTopology(tetra, m);

  const PolygonMesh lone = polygons({{0, 0, 0}, {1, 0, 0}, {0, 0.01, 0}}, {{0, 1, 2}});
  m = lone;
  EXPECT_EQ(collapseShortEdges(&m, &flags, upTo(0.1)), 0);
  EXPECT_EQ(m.numFaces(), 1);
}

TEST(ShortEdges, ATipOffTheNewFacesStaysAndPinnedVerticesDoNotMove) {
  // The pentagons of the interior case with b lifted off the plane: moving
  // it onto a would cut off a lobe 0.3 high.
  const std::vector<Vec3> lifted = {{0, 0, 0}, {1, 0, 0}, {1, 0.02, 0.3}, {1, 1, 0},
                                    {0, 1, 0}, {2, 0, 0}, {2, 1, 0}};
  const std::vector<std::vector<int>> faces = {{0, 1, 2, 3, 4}, {1, 5, 6, 3, 2}};
  PolygonMesh m = polygons(lifted, faces);
  std::vector<char> flags;
  ShortEdgeOptions o = upTo(0.5);
  o.max_deviation = 0.01;
  EXPECT_EQ(collapseShortEdges(&m, &flags, o), 0);
  // Within the bound it goes.
  std::vector<Vec3> low = lifted;
  low[2].z() = 0.005;
  m = polygons(low, faces);
  EXPECT_EQ(collapseShortEdges(&m, &flags, o), 1);
  // Pinned, b stays and a moves onto it instead: the border then passes
  // 0.02 from where a was, beyond the bound; within a looser one it goes.
  // Both pinned, nothing moves.
  m = polygons(low, faces);
  std::vector<char> pinned(7, 0);
  pinned[2] = 1;
  EXPECT_EQ(collapseShortEdges(&m, &flags, o, pinned), 0);
  o.max_deviation = 0.05;
  m = polygons(low, faces);
  std::vector<int> map;
  EXPECT_EQ(collapseShortEdges(&m, &flags, o, pinned, &map), 1);
  EXPECT_EQ(map[1], -1);
  EXPECT_EQ(m.positions[map[2]], low[2]);
  pinned[1] = 1;
  m = polygons(low, faces);
  EXPECT_EQ(collapseShortEdges(&m, &flags, o, pinned), 0);
}

TEST(ShortEdges, RandomShortSidesOnACylinderKeepItsTopology) {
  // A quad cylinder whose rows are split by points close to its vertices:
  // pentagons with a short side everywhere, on the borders and inside.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(0.002, 0.02);
  const int nu = 16, nv = 6;
  PolygonMesh m;
  auto at = [&](double u, double v) {
    const double a = 2 * 3.14159265358979 * u / nu;
    return Vec3(std::cos(a), std::sin(a), v / nv * 2);
  };
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) m.positions.push_back(at(i, j));
  auto id = [&](int i, int j) { return j * nu + (i % nu); };
  // Per row edge (i, j)-(i+1, j), a point just after (i, j) on every other one.
  std::vector<int> extra(nu * (nv + 1), -1);
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; i += 2) {
      extra[id(i, j)] = m.numVertices();
      m.positions.push_back(at(i + jitter(rng), j));
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      std::vector<int> face = {id(i, j)};
      if (extra[id(i, j)] >= 0) face.push_back(extra[id(i, j)]);
      face.push_back(id(i + 1, j));
      face.push_back(id(i + 1, j + 1));
      if (extra[id(i, j + 1)] >= 0) face.push_back(extra[id(i, j + 1)]);
      face.push_back(id(i, j + 1));
      m.addFace(face);
    }
  const PolygonMesh before = m;
  std::vector<char> flags(m.numFaces(), 0);
  const int collapsed = collapseShortEdges(&m, &flags, upTo(0.05));
  EXPECT_GT(collapsed, nu / 2);
  expectSameTopology(before, m);
  EXPECT_EQ(static_cast<int>(flags.size()), m.numFaces());
  EXPECT_GT(countSize(m, 4), countSize(before, 4));
  EXPECT_EQ(countSize(m, 4), m.numFaces());  // every hexagon and pentagon mended
}

TEST(ShortEdges, EveryCollapseKeepsTheTopologyOfShapesWithBordersHandlesAndParts) {
  // Triangle and quad-dominant meshes of closed, open and multi-part shapes
  // with jittered vertices, every geometric bound off: the collapses must
  // keep them manifold, oriented and of the same components, Euler
  // characteristic and boundary loops, and must never add an odd face.
  TriangleMesh open_box = shapes::cube(5);
  open_box.triangles.erase(open_box.triangles.begin(), open_box.triangles.begin() + 50);
  TriangleMesh parts = shapes::torus(2, 0.7, 18, 10);  // a handle beside a ball
  const TriangleMesh ball = shapes::icosphere(2);
  const int offset = parts.numVertices();
  for (const Vec3& p : ball.positions) parts.positions.push_back(p + Vec3(5, 0, 0));
  for (const auto& t : ball.triangles)
    parts.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const std::vector<TriangleMesh> shapes_to_try = {shapes::grid(9),
                                                   shapes::cappedCylinder(1, 2, 16, 6, 3), open_box,
                                                   shapes::icosphere(3), parts};
  std::mt19937 rng(11);
  int collapsed_total = 0;
  for (size_t i = 0; i < shapes_to_try.size(); ++i) {
    for (int trial = 0; trial < 3; ++trial) {
      TriangleMesh mesh = shapes_to_try[i];
      std::normal_distribution<double> jitter(0.0, 0.01 * (trial + 1));
      for (Vec3& p : mesh.positions) p += Vec3(jitter(rng), jitter(rng), jitter(rng));
      // Trial 0 as triangles, with sides up to the shape's size: every collapse
      // removes two of them, so the guards alone stop the coarsening.
      PolygonMesh m;
      m.positions = mesh.positions;
      if (trial == 0)
        for (const auto& t : mesh.triangles) m.addFace({t[0], t[1], t[2]});
      else
        for (const auto& f : pairTrianglesIntoQuads(mesh.positions, mesh.triangles)) m.addFace(f);
      const PolygonMesh before = m;
      const PolygonMeshCheck c0 = checkPolygonMesh(before);
      ASSERT_TRUE(c0.valid()) << i;
      const int odd_before = m.numFaces() - countSize(m, 4);
      std::vector<char> flags(m.numFaces(), 0);
      ShortEdgeOptions o = upTo(trial == 0 ? 10.0 : 0.3);
      o.max_deviation = 10.0;  // topology only
      o.min_cosine = -1.0;
      o.max_passes = 1000;
      const int collapsed = collapseShortEdges(&m, &flags, o);
      collapsed_total += collapsed;
      if (trial == 0)
        std::printf("shape %zu: %d of %d vertices collapsed, %d faces left\n", i, collapsed,
                    before.numVertices(), m.numFaces());
      expectSameTopology(before, m);
      EXPECT_LE(m.numFaces() - countSize(m, 4), odd_before) << "shape " << i;
      EXPECT_EQ(static_cast<int>(flags.size()), m.numFaces());
    }
  }
  EXPECT_GT(collapsed_total, 0);
}

}  // namespace
}  // namespace aq
