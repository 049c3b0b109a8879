// Local repair of cells that do not close (cell_repair.h), on analytic
// shapes whose bad cells are known: a hole smaller than the spacing, a tube
// thinner than it.
#include <gtest/gtest.h>

#include <cmath>

#include "aabb_tree.h"
#include "cell_repair.h"
#include "elimination.h"
#include "errors.h"
#include "extract.h"
#include "pgp_test_util.h"
#include "shapes.h"
#include "test_util.h"

namespace aq {
namespace {

// A unit square of n × n quads (two triangles each) without the triangles
// whose centroid lies within `half` of the centre (a square hole).
TriangleMesh squareWithHole(int n, double half) {
  const TriangleMesh grid = shapes::grid(n);
  TriangleMesh out;
  std::vector<int> index(grid.numVertices(), -1);
  for (const auto& t : grid.triangles) {
    const Vec3 c = (grid.positions[t[0]] + grid.positions[t[1]] + grid.positions[t[2]]) / 3.0;
    if (std::abs(c.x() - 0.5) < half && std::abs(c.y() - 0.5) < half) continue;
    std::array<int, 3> tri;
    for (int k = 0; k < 3; ++k) {
      if (index[t[k]] < 0) {
        index[t[k]] = out.numVertices();
        out.positions.push_back(grid.positions[t[k]]);
      }
      tri[k] = index[t[k]];
    }
    out.triangles.push_back(tri);
  }
  return out;
}

struct Repaired {
  Extraction extraction;
  CellDefects defects;
  CellRepairReport report;
  PolygonMeshCheck before, after;
};

Repaired extractAndRepair(const TriangleMesh& m, const CrossField& field, double spacing,
                          double target_edge, CellRepairOptions options = {}) {
  const Topology topo(m);
  const test::QuadRun run = test::runQuad(m, field, spacing);
  Repaired r;
  ExtractOptions record;
  record.record_cells = true;
  r.extraction = extractMesh(run.graph, {}, record);
  r.before = checkPolygonMesh(r.extraction.mesh);
  r.defects = findCellDefects(run.graph, m, topo, r.extraction);
  options.target_edge = target_edge;
  r.report = repairCells(run.graph, m, topo, r.defects, &r.extraction, options);
  r.after = checkPolygonMesh(r.extraction.mesh);
  return r;
}

// Every face the repair did not replace is still there, flagged as kept.
void expectOnlyRepairedFacesReplaced(const Repaired& r) {
  ASSERT_EQ(r.extraction.repaired.size(), static_cast<size_t>(r.after.faces));
  const int kept =
      static_cast<int>(std::count(r.extraction.repaired.begin(), r.extraction.repaired.end(), 0));
  EXPECT_EQ(kept, r.before.faces - r.report.repaired_cells);
}

TEST(CellRepair, AHoleSmallerThanTheSpacingIsRepairedWhereItIs) {
  // A 0.04-wide hole, lines every 0.1 at 30° to the sides: some cell holds
  // the hole without touching it (an annulus), or its lines miss it.
  const TriangleMesh m = squareWithHole(50, 0.02);
  const Topology topo(m);
  const CrossField field = test::analyticField(
      m, topo, [](const Vec3&, const Vec3&) { return Vec3(std::cos(0.5), std::sin(0.5), 0); });
  const Repaired r = extractAndRepair(m, field, 0.1, 0.1);
  ASSERT_NE(r.before.euler_characteristic, 0) << "the hole should sit inside a cell";
  EXPECT_GE(r.defects.count, 1);
  EXPECT_GE(r.report.repaired_cells, 1);
  EXPECT_EQ(r.report.failed_components, 0);
  EXPECT_TRUE(r.after.valid());
  EXPECT_EQ(r.after.euler_characteristic, 0);
  EXPECT_EQ(r.after.boundary_loops, 2);
  EXPECT_EQ(r.after.components, 1);
  // Local: the repair covers a few cells of the square, the rest stays as it was.
  EXPECT_LT(r.report.repaired_area, 0.1);
  expectOnlyRepairedFacesReplaced(r);
  EXPECT_LT(r.report.repaired_cells, r.before.faces / 10);
  // On the plane, and the hole, smaller than a cell (perimeter 0.16 against
  // edges of 0.1), a triangle on three of its input corners (as a round hole
  // of that size is): every vertex on it is a corner.
  for (const Vec3& p : r.extraction.mesh.positions) EXPECT_NEAR(p.z(), 0.0, 1e-12);
  int hole_corners = 0, hole_vertices = 0;
  for (const Vec3& p : r.extraction.mesh.positions) {
    const double dx = std::abs(p.x() - 0.5), dy = std::abs(p.y() - 0.5);
    hole_vertices += dx < 0.02 + 1e-9 && dy < 0.02 + 1e-9 &&
                     (std::abs(dx - 0.02) < 1e-9 || std::abs(dy - 0.02) < 1e-9);
    hole_corners += std::abs(dx - 0.02) < 1e-9 && std::abs(dy - 0.02) < 1e-9;
  }
  EXPECT_EQ(hole_corners, 3);
  EXPECT_EQ(hole_vertices, 3);
}

TEST(CellRepair, ABadCellJoinedWithItsNeighboursIsRepairedAsOne) {
  // The hole of the test above, lines at 0.08 that miss it. A bad cell that
  // never joins pins the lines beside the hole to the end of the
  // elimination; one that may grow to max_bad_area lets them go, and the
  // joined cell is repaired as one.
  const TriangleMesh m = squareWithHole(50, 0.02);
  const Topology topo(m);
  const CrossField field = test::analyticField(
      m, topo, [](const Vec3&, const Vec3&) { return Vec3(std::cos(0.5), std::sin(0.5), 0); });
  const test::QuadRun run = test::runQuad(m, field, 0.08);
  ExtractOptions record;
  record.record_cells = true;
  const Extraction dense = extractMesh(run.graph, {}, record);
  const CellDefects defects = findCellDefects(run.graph, m, topo, dense);
  ASSERT_GE(defects.count, 1);
  EliminationOptions eo;
  eo.cells = &dense.cells;
  eo.bad_cells = &defects.bad;
  eo.max_aspect = 1e9;  // only the cell guard decides
  const EliminationSequence pinned = eliminateLines(run.graph, eo);
  constexpr double kMaxBadArea = 0.25 * 0.25;
  eo.max_bad_area = kMaxBadArea;
  const EliminationSequence joined = eliminateLines(run.graph, eo);
  EXPECT_GT(joined.order.size(), pinned.order.size());
  EXPECT_LT(joined.vertex_count.back(), pinned.vertex_count.back());
  // Every prefix of the longer order extracts and repairs into the input's
  // topology, and the repaired region stays local.
  const int nl = static_cast<int>(run.graph.lines.size());
  const int last = static_cast<int>(joined.order.size());
  int checked = 0, joined_bad_prefixes = 0;
  const int pinned_last = static_cast<int>(pinned.order.size());
  std::vector<int> prefixes;
  for (int p = 0; p < pinned_last; p += std::max(1, pinned_last / 8)) prefixes.push_back(p);
  for (int p = pinned_last; p <= last; ++p) prefixes.push_back(p);
  for (int p : prefixes) {
    Extraction e = extractMesh(run.graph, joined.keepMask(p, nl), record);
    const PolygonMeshCheck before = checkPolygonMesh(e.mesh);
    CellRepairOptions ro;
    ro.target_edge = 0.1;
    ro.max_growth = 0;  // the joined cell itself, found as bad, is the repair
    const CellRepairReport report = repairCells(run.graph, m, topo, defects, &e, ro);
    const PolygonMeshCheck after = checkPolygonMesh(e.mesh);
    SCOPED_TRACE("prefix " + std::to_string(p) + " of " + std::to_string(last));
    EXPECT_EQ(report.failed_components, 0);
    EXPECT_TRUE(after.valid());
    EXPECT_EQ(after.euler_characteristic, 0);
    EXPECT_EQ(after.boundary_loops, 2);
    EXPECT_EQ(after.components, 1);
    EXPECT_LT(report.repaired_area, 0.15);
    joined_bad_prefixes += p > pinned_last && before.euler_characteristic != 0;
    ++checked;
  }
  EXPECT_GE(checked, 8);
  EXPECT_GE(joined_bad_prefixes, 1) << "no prefix past " << pinned_last << " joins the hole's cell";

  // Every line around the bad cell removed (a cross of joined cells, far
  // past the bound): still found and repaired in place.
  std::vector<char> keep(nl, 1);
  int enclosed = 0;
  for (int c = 0; c < dense.cells.numCycles(); ++c) {
    if (!defects.bad[c] || dense.cells.cycle_face[c] < 0) continue;
    for (int k = dense.cells.cycle_start[c]; k < dense.cells.cycle_start[c + 1]; ++k) {
      const int line = dense.cells.arcs[dense.cells.cycle_arcs[k] / 2].line;
      if (run.graph.lines[line].family >= 0) keep[line] = 0;
    }
    ++enclosed;
    break;
  }
  ASSERT_EQ(enclosed, 1);
  Extraction e = extractMesh(run.graph, keep, record);
  CellRepairOptions ro;
  ro.target_edge = 0.1;
  ro.max_growth = 0;
  const CellRepairReport report = repairCells(run.graph, m, topo, defects, &e, ro);
  const PolygonMeshCheck after = checkPolygonMesh(e.mesh);
  EXPECT_EQ(report.failed_components, 0);
  EXPECT_GE(report.repaired_cells, 1);
  EXPECT_TRUE(after.valid());
  EXPECT_EQ(after.euler_characteristic, 0);
  EXPECT_EQ(after.boundary_loops, 2);
}

// The largest distance from a vertex of `m` to the faces of `mesh`.
double farthestVertex(const TriangleMesh& m, const PolygonMesh& mesh) {
  const AabbTree tree(triangulate(mesh));
  double farthest = 0;
  for (const Vec3& p : m.positions) farthest = std::max(farthest, tree.closestPoint(p).distance());
  return farthest;
}

TEST(CellRepair, AFaceTheSurfaceRisesFarAboveIsRepaired) {
  // A needle 0.3 tall and 0.04 wide on a flat square, lines every 0.1: no
  // crossing of two lines lies on it, so the face around it cuts it off,
  // though every cell closes. With max_height that face alone is repaired,
  // and its triangles, coarsened within max_deviation, keep the needle (a
  // pyramid from its tip to the cell's corners).
  TriangleMesh m = shapes::grid(50);
  for (Vec3& p : m.positions)
    if ((p - Vec3(0.5, 0.5, 0)).norm() < 1e-9) p.z() = 0.3;
  const Topology topo(m);
  const CrossField field = test::analyticField(
      m, topo, [](const Vec3&, const Vec3&) { return Vec3(std::cos(0.5), std::sin(0.5), 0); });
  const Repaired plain = extractAndRepair(m, field, 0.1, 0.1);
  ASSERT_TRUE(plain.before.valid());
  EXPECT_EQ(plain.report.repaired_cells, 0);
  EXPECT_GT(farthestVertex(m, plain.extraction.mesh), 0.2) << "the face should cut the needle";

  CellRepairOptions options;
  options.max_height = 0.075;
  options.max_deviation = 0.05;
  const Repaired r = extractAndRepair(m, field, 0.1, 0.1, options);
  EXPECT_EQ(r.defects.count, 0);
  EXPECT_GE(r.report.repaired_cells, 1);
  EXPECT_LE(r.report.repaired_cells, 4);
  EXPECT_EQ(r.report.failed_components, 0);
  EXPECT_TRUE(r.after.valid());
  EXPECT_EQ(r.after.euler_characteristic, 1);
  EXPECT_EQ(r.after.boundary_loops, 1);
  EXPECT_EQ(r.after.components, 1);
  EXPECT_LT(farthestVertex(m, r.extraction.mesh), 0.075);
  // Local: the other faces stay as they were.
  expectOnlyRepairedFacesReplaced(r);
}

TEST(CellRepair, APartNoLineCrossesIsReportedNotGuessed) {
  // A tube far thinner than the spacing: no two lines cross on it, there is
  // no cell to repair; the part is reported as failed (the pipeline then
  // keeps its own triangles, coarsened).
  const TriangleMesh m = shapes::torus(1.0, 0.02, 120, 12);
  const Topology topo(m);
  const Repaired r = extractAndRepair(m, test::torusField(m, topo), 0.3, 0.3);
  EXPECT_EQ(r.before.faces, 0);
  EXPECT_EQ(r.report.failed_components, 1);
  EXPECT_EQ(r.report.repaired_cells, 0);
}

TEST(CellRepair, AValidExtractionIsLeftAlone) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 120, 36);
  const Topology topo(m);
  const Repaired r = extractAndRepair(m, test::torusField(m, topo), 2 * M_PI * 0.3 / 10, 0.2);
  EXPECT_EQ(r.defects.count, 0);
  EXPECT_EQ(r.report.repaired_cells, 0);
  EXPECT_EQ(r.after.faces, r.before.faces);
  EXPECT_EQ(test::quadFraction(r.extraction.mesh), 1.0);
}

TEST(CellRepair, RequiresTheRecordedCells) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 40, 12);
  const Topology topo(m);
  const test::QuadRun run = test::runQuad(m, test::torusField(m, topo), 0.4);
  Extraction plain = extractMesh(run.graph);
  EXPECT_THROW(findCellDefects(run.graph, m, topo, plain), InvalidInputError);
  EXPECT_THROW(repairCells(run.graph, m, topo, CellDefects(), &plain), InvalidInputError);
}

}  // namespace
}  // namespace aq
