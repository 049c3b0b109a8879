#include <gtest/gtest.h>

#include "lines.h"
#include "pgp_test_util.h"
#include "shapes.h"

namespace aq {
namespace {

// Torus: every meridian crosses every parallel exactly once; all lines closed.
TEST(Lines, TorusLinesAreClosedAndCrossOnce) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 120, 36);
  const Topology topo(m);
  const auto run = test::runQuad(m, test::torusField(m, topo), 2 * M_PI * 0.3 / 8);
  const LineGraph& g = run.graph;
  EXPECT_EQ(g.inconsistent_faces, 0);
  int n0 = 0, n1 = 0;
  for (const DenseLine& l : g.lines) {
    EXPECT_TRUE(l.closed);
    EXPECT_EQ(l.begin, LineEnd::None);
    (l.family == 0 ? n0 : n1)++;
  }
  EXPECT_EQ(n1, 8);  // 8 periods around the tube
  EXPECT_GT(n0, 20);
  EXPECT_EQ(static_cast<int>(g.nodes.size()), n0 * n1);
  for (const LineNode& node : g.nodes) EXPECT_EQ(node.kind, NodeKind::Crossing);
  for (const DenseLine& l : g.lines) {
    EXPECT_EQ(static_cast<int>(l.nodes.size()), l.family == 0 ? n1 : n0);
    EXPECT_NEAR(l.length(), l.family == 1 ? 2 * M_PI * (1.0 + 0.3 * 0) : 2 * M_PI * 0.3,
                l.family == 1 ? 2 * M_PI * 0.31 : 0.05);
  }
  const LineGraphCheck check = checkLineGraph(g);
  EXPECT_TRUE(check.valid()) << check.bad_degree << " " << check.bad_direction << " "
                             << check.same_family_crossings;
}

// Flat square with a constant field: straight lines from border to border.
TEST(Lines, GridLinesEndOnTheBoundary) {
  const TriangleMesh m = shapes::grid(30);
  const Topology topo(m);
  const CrossField f =
      test::analyticField(m, topo, [](const Vec3&, const Vec3&) { return Vec3(1, 0.3, 0); });
  const auto run = test::runQuad(m, f, 0.1);
  const LineGraph& g = run.graph;
  EXPECT_EQ(run.param.numSingularFaces(), 0);
  int boundary_lines = 0, corners = 0, hits = 0, crossings = 0;
  for (const DenseLine& l : g.lines) {
    if (!l.removable) {
      ++boundary_lines;
      EXPECT_TRUE(l.closed);
      continue;
    }
    EXPECT_FALSE(l.closed);
    EXPECT_EQ(l.begin, LineEnd::Boundary);
    EXPECT_EQ(l.end, LineEnd::Boundary);
  }
  for (const LineNode& n : g.nodes) {
    corners += n.kind == NodeKind::Corner;
    hits += n.kind == NodeKind::Boundary;
    crossings += n.kind == NodeKind::Crossing;
  }
  EXPECT_EQ(boundary_lines, 1);
  EXPECT_EQ(corners, 4);
  EXPECT_EQ(hits, 2 * g.numInteriorLines());
  EXPECT_GT(crossings, 50);
  const LineGraphCheck check = checkLineGraph(g);
  EXPECT_TRUE(check.valid()) << check.bad_degree << " " << check.bad_direction << " "
                             << check.same_family_crossings;
}

// Values exactly on the levels at many vertices: the symbolic rule keeps every
// face consistent (each level crosses a face border 0 or 2 times).
TEST(Lines, ExactTiesAtVerticesAreConsistent) {
  const TriangleMesh m = shapes::grid(8);
  const Topology topo(m);
  Parameterization p;
  p.spacing = 0.25;
  p.coords.resize(m.numVertices());
  std::vector<Vec2> global(m.numVertices());
  for (int v = 0; v < m.numVertices(); ++v) {
    global[v] = Vec2(4 * m.positions[v].x(), 4 * m.positions[v].y());  // exact: x = i/8
    p.coords[v] =
        Vec2(global[v][0] - std::floor(global[v][0]), global[v][1] - std::floor(global[v][1]));
  }
  p.transform.resize(topo.numHalfedges());
  for (int h = 0; h < topo.numHalfedges(); ++h) {
    const int i = topo.from(h), j = topo.to(h);
    const Vec2 k = (global[i] - p.coords[i]) - (global[j] - p.coords[j]);
    p.transform[h].k = {static_cast<int>(std::lround(k[0])), static_cast<int>(std::lround(k[1]))};
  }
  p.singular.assign(m.numFaces(), 0);
  const LineGraph g = traceLines(m, topo, p);
  EXPECT_EQ(g.inconsistent_faces, 0);
  EXPECT_EQ(g.numInteriorLines(), 8);  // levels 1..4 of each family (4 lies just inside x = 1)
  const LineGraphCheck check = checkLineGraph(g);
  EXPECT_EQ(check.bad_degree, 0);
  EXPECT_EQ(check.bad_direction, 0);
}

TEST(Lines, SphereLinesEndAtSingularities) {
  const TriangleMesh m = shapes::icosphere(4);
  const Topology topo(m);
  const auto run = test::runQuad(m, test::cubeField(m, topo), 0.2);
  const LineGraph& g = run.graph;
  EXPECT_EQ(g.inconsistent_faces, 0);
  for (const DenseLine& l : g.lines) {
    if (!l.closed) {
      EXPECT_EQ(l.begin, LineEnd::Singular);
      EXPECT_EQ(l.end, LineEnd::Singular);
    }
  }
  const LineGraphCheck check = checkLineGraph(g);
  EXPECT_EQ(check.bad_degree, 0);
  EXPECT_EQ(check.bad_direction, 0);
}

// ---- boundary corners at the lines' scale ----------------------------------

std::vector<int> cornerIndices(const std::vector<char>& corner) {
  std::vector<int> out;
  for (int q = 0; q < static_cast<int>(corner.size()); ++q)
    if (corner[q]) out.push_back(q);
  return out;
}

// A w × h rectangle, its sides split into `steps` points each, its corners cut
// by a chamfer of `chamfer` (two 45° turns each) when > 0.
std::vector<Vec3> rectangleLoop(double w, double h, int steps, double chamfer) {
  const Vec3 corners[4] = {{0, 0, 0}, {w, 0, 0}, {w, h, 0}, {0, h, 0}};
  std::vector<Vec3> loop;
  for (int k = 0; k < 4; ++k) {
    const Vec3 a = corners[k], b = corners[(k + 1) % 4];
    const Vec3 d = (b - a).normalized();
    const Vec3 from = a + chamfer * d, to = b - chamfer * d;
    for (int i = 0; i < steps; ++i) loop.push_back(from + (to - from) * (double(i) / steps));
    if (chamfer == 0) continue;
    loop.push_back(to);  // the chamfer runs from `to` to the next side's start
  }
  return loop;
}

TEST(BoundaryCorners, SquareKeepsItsFourCorners) {
  const std::vector<Vec3> loop = rectangleLoop(1, 1, 5, 0);
  EXPECT_EQ(cornerIndices(boundaryCorners(loop, 0.1, 0.61)), (std::vector<int>{0, 5, 10, 15}));
  // A square smaller than the window still keeps all four.
  const std::vector<Vec3> small = rectangleLoop(0.04, 0.04, 1, 0);
  EXPECT_EQ(cornerIndices(boundaryCorners(small, 0.05, 0.61)).size(), 4u);
}

TEST(BoundaryCorners, ChamferFinerThanTheWindowIsOneCorner) {
  const std::vector<Vec3> loop = rectangleLoop(2, 1, 10, 0.01);  // 8 turns of 45°
  EXPECT_EQ(cornerIndices(boundaryCorners(loop, 0.0, 0.61)).size(), 8u);
  const std::vector<int> corners = cornerIndices(boundaryCorners(loop, 0.1, 0.61));
  ASSERT_EQ(corners.size(), 4u);
  // One at each corner of the rectangle: within the chamfer.
  const Vec3 rect[4] = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}};
  for (const Vec3& c : rect) {
    double nearest = 1e9;
    for (int q : corners) nearest = std::min(nearest, (loop[q] - c).norm());
    EXPECT_LT(nearest, 0.011);
  }
}

TEST(BoundaryCorners, SmallPolygonalHoleKeepsAFewCornersAndACircleNone) {
  // A hexagonal hole a tenth of the window across: 6 turns of 60°, at most 4 kept.
  std::vector<Vec3> hexagon, circle;
  for (int k = 0; k < 6; ++k)
    hexagon.push_back(Vec3(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3), 0) * 0.01);
  for (int k = 0; k < 64; ++k)
    circle.push_back(Vec3(std::cos(k * M_PI / 32), std::sin(k * M_PI / 32), 0));
  EXPECT_EQ(cornerIndices(boundaryCorners(hexagon, 0.0, 0.61)).size(), 6u);
  const size_t kept = cornerIndices(boundaryCorners(hexagon, 0.1, 0.61)).size();
  EXPECT_GE(kept, 1u);
  EXPECT_LE(kept, 4u);
  EXPECT_TRUE(cornerIndices(boundaryCorners(circle, 0.1, 0.61)).empty());
  EXPECT_TRUE(cornerIndices(boundaryCorners(circle, 0.0, 0.61)).empty());
}

}  // namespace
}  // namespace aq
