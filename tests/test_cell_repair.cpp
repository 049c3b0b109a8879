// Local repair of cells that do not close (cell_repair.h), on analytic
// shapes whose bad cells are known: a hole smaller than the spacing, a tube
// thinner than it.
#include <gtest/gtest.h>

#include <cmath>

#include "cell_repair.h"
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
                          double target_edge) {
  const Topology topo(m);
  const test::QuadRun run = test::runQuad(m, field, spacing);
  Repaired r;
  ExtractOptions record;
  record.record_cells = true;
  r.extraction = extractMesh(run.graph, {}, record);
  r.before = checkPolygonMesh(r.extraction.mesh);
  r.defects = findCellDefects(run.graph, m, topo, r.extraction);
  CellRepairOptions options;
  options.target_edge = target_edge;
  r.report = repairCells(run.graph, m, topo, r.defects, &r.extraction, options);
  r.after = checkPolygonMesh(r.extraction.mesh);
  return r;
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
  ASSERT_EQ(r.extraction.repaired.size(), static_cast<size_t>(r.after.faces));
  const int kept =
      static_cast<int>(std::count(r.extraction.repaired.begin(), r.extraction.repaired.end(), 0));
  EXPECT_EQ(kept, r.before.faces - r.report.repaired_cells);
  EXPECT_LT(r.report.repaired_cells, r.before.faces / 10);
  // On the plane, and the hole's corners are the input's (its boundary is kept).
  for (const Vec3& p : r.extraction.mesh.positions) EXPECT_NEAR(p.z(), 0.0, 1e-12);
  int hole_corners = 0;
  for (const Vec3& p : r.extraction.mesh.positions)
    hole_corners += std::abs(std::abs(p.x() - 0.5) - 0.02) < 1e-9 &&
                    std::abs(std::abs(p.y() - 0.5) - 0.02) < 1e-9;
  EXPECT_EQ(hole_corners, 4);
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
