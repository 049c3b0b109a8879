// Greedy line elimination (paper §III) on hand-built line graphs with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cell_repair.h"
#include "elimination.h"
#include "pgp_test_util.h"
#include "shapes.h"

namespace {

// The parallels (family 0, fixed v, around the axis) and meridians (family 1,
// fixed u, around the tube) of a torus as a line graph of closed lines.
aq::LineGraph torusGraph(int parallels, const std::vector<double>& us, double R = 2.0,
                         double r = 0.5);

aq::LineGraph torusGraph(int parallels, int meridians, double R = 2.0, double r = 0.5) {
  std::vector<double> us(meridians);
  for (int m = 0; m < meridians; ++m) us[m] = 2 * M_PI * m / meridians;
  return torusGraph(parallels, us, R, r);
}

// Meridians at the given angles u (increasing, in [0, 2π)).
aq::LineGraph torusGraph(int parallels, const std::vector<double>& us, double R, double r) {
  const int meridians = static_cast<int>(us.size());
  aq::LineGraph g;
  g.lines.resize(parallels + meridians);
  for (int p = 0; p < parallels; ++p) {
    g.lines[p].family = 0;
    g.lines[p].closed = true;
  }
  for (int m = 0; m < meridians; ++m) {
    g.lines[parallels + m].family = 1;
    g.lines[parallels + m].closed = true;
  }
  // Node (p, m) at v = 2πp/parallels, u = 2πm/meridians.
  for (int p = 0; p < parallels; ++p)
    for (int m = 0; m < meridians; ++m) {
      const double v = 2 * M_PI * p / parallels, u = us[m];
      aq::LineNode node;
      node.kind = aq::NodeKind::Crossing;
      node.position = aq::Vec3((R + r * std::cos(v)) * std::cos(u),
                               (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
      node.lines = {p, parallels + m};
      g.nodes.push_back(node);
    }
  for (int p = 0; p < parallels; ++p)
    for (int m = 0; m < meridians; ++m) g.lines[p].nodes.push_back(p * meridians + m);
  for (int m = 0; m < meridians; ++m)
    for (int p = 0; p < parallels; ++p) g.lines[parallels + m].nodes.push_back(p * meridians + m);
  return g;
}

}  // namespace

TEST(Elimination, ErrorMatchesTheTurningAngleOfTheCrossingLines) {
  // A parallel is crossed by meridians, which turn by 2π/parallels at every node;
  // a meridian is crossed by parallels, which turn by 2π/meridians.
  const int parallels = 12, meridians = 48;
  const aq::LineGraph g = torusGraph(parallels, meridians);
  aq::EliminationOptions only_normals;
  only_normals.alpha_n = 1.0;
  only_normals.alpha_v = 0.0;
  const std::vector<double> e = aq::lineErrors(g, only_normals);
  EXPECT_NEAR(e[0], 1.0 - std::exp(-2 * M_PI / parallels), 1e-9);
  EXPECT_NEAR(e[parallels], 1.0 - std::exp(-2 * M_PI / meridians), 1e-9);
  // Ev at the default weights: at a node v2 of parallel 0 (v = 0) the meridian
  // turns by dv between chords c = 2r·sin(dv/2); removing v2 moves the surface
  // by h = c·sin(dv/2) over a strip |v1v3| = 2c·cos(dv/2) wide and |v2v6| =
  // 2(R + r)·sin(du/2) long. Every node sees the same, so Ev(L) (the mean) is
  // h²·|v1v3|·|v2v6| / unit⁴, unit being the mean arc length of the graph.
  const double dv = 2 * M_PI / parallels, du = 2 * M_PI / meridians;
  auto expectedError = [&](double R, double r) {
    const double c = 2 * r * std::sin(dv / 2);
    const double h = c * std::sin(dv / 2), width = 2 * c * std::cos(dv / 2);
    const double along = 2 * (R + r) * std::sin(du / 2);
    double arcs = 0;  // each parallel has `meridians` arcs, each meridian `parallels`
    for (int p = 0; p < parallels; ++p)
      arcs += meridians * 2 * (R + r * std::cos(2 * M_PI * p / parallels)) * std::sin(du / 2);
    arcs += meridians * parallels * c;
    const double unit = arcs / (2.0 * meridians * parallels);
    const double ev = h * h * width * along / std::pow(unit, 4);
    return 0.5 * (1.0 - std::exp(-dv)) + 0.5 * (1.0 - std::exp(-ev));
  };
  const std::vector<double> d = aq::lineErrors(g);
  EXPECT_NEAR(d[0], expectedError(2.0, 0.5), 1e-9);
  EXPECT_LT(d[parallels], d[0]);
  // Both terms are dimensionless: the same torus 1000 times larger (or smaller) scores the same.
  for (double scale : {1e-3, 1e3}) {
    const std::vector<double> scaled = aq::lineErrors(torusGraph(parallels, meridians, 2.0 * scale, 0.5 * scale));
    for (size_t l = 0; l < d.size(); ++l) EXPECT_NEAR(scaled[l], d[l], 1e-9) << "line " << l;
  }
}

TEST(Elimination, AHelixIsPricedByTheGapItsRemovalOpens) {
  // On a torus of 12 rows (v) by 24 meridians, rows 0-5 are one open helix
  // winding six times around the axis, rows 6-11 closed parallels. Along a
  // meridian the helix's nodes follow each other, so removing the helix
  // removes all six at once: the meridian then runs from row 11 to row 6,
  // and on the tube's circle its turn there is half the arc between them,
  // 3.5 rows, at every crossing of the helix (the kitten's neck was one such
  // helix, priced as one row's turn and removed early).
  const int rows = 12, helix_rows = 6, meridians = 24;
  const double R = 2.0, r = 0.5, dv = 2 * M_PI / rows;
  const int parallels = rows - helix_rows;
  aq::LineGraph g;
  g.lines.resize(1 + parallels + meridians);
  g.lines[0].family = 0;
  for (int p = 0; p < parallels; ++p) {
    g.lines[1 + p].family = 0;
    g.lines[1 + p].closed = true;
  }
  for (int m = 0; m < meridians; ++m) {
    g.lines[1 + parallels + m].family = 1;
    g.lines[1 + parallels + m].closed = true;
  }
  auto add = [&](double v, double u, int line, int meridian) {
    aq::LineNode node;
    node.position = aq::Vec3((R + r * std::cos(v)) * std::cos(u),
                             (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    node.lines = {line, 1 + parallels + meridian};
    g.nodes.push_back(node);
    g.lines[line].nodes.push_back(static_cast<int>(g.nodes.size()) - 1);
  };
  // Per meridian, its nodes in order of v: first the helix's, then the parallels'.
  std::vector<std::vector<int>> along(meridians);
  for (int p = 0; p < helix_rows; ++p)
    for (int m = 0; m < meridians; ++m) {
      add((p + double(m) / meridians) * dv, 2 * M_PI * m / meridians, 0, m);
      along[m].push_back(static_cast<int>(g.nodes.size()) - 1);
    }
  for (int p = 0; p < parallels; ++p)
    for (int m = 0; m < meridians; ++m) {
      add((helix_rows + p) * dv, 2 * M_PI * m / meridians, 1 + p, m);
      along[m].push_back(static_cast<int>(g.nodes.size()) - 1);
    }
  for (int m = 0; m < meridians; ++m) g.lines[1 + parallels + m].nodes = along[m];

  aq::EliminationOptions only_normals;
  only_normals.alpha_n = 1.0;
  only_normals.alpha_v = 0.0;
  const std::vector<double> e = aq::lineErrors(g, only_normals);
  EXPECT_NEAR(e[0], 1.0 - std::exp(-3.5 * dv), 1e-9);
  // A parallel between two others: one row's turn.
  EXPECT_NEAR(e[1 + parallels / 2], 1.0 - std::exp(-dv), 1e-9);
  // At the default weights too it costs more than any parallel.
  const std::vector<double> d = aq::lineErrors(g);
  for (int p = 0; p < parallels; ++p) EXPECT_GT(d[0], d[1 + p]) << "parallel " << p;
}

TEST(Elimination, TheVolumeTermChangesTheOrder) {
  // A torus whose meridians are unevenly spaced. En of a parallel is the
  // meridians' turn, the same at every node; Ev grows with the gaps between
  // parallels and along them, so at αn = 0.8 moving αv alone reorders lines.
  std::vector<double> us;
  for (int m = 0; m < 24; ++m) us.push_back(M_PI * m / 24);       // dense half
  for (int m = 0; m < 8; ++m) us.push_back(M_PI + M_PI * m / 8);  // sparse half
  const aq::LineGraph g = torusGraph(12, us);
  aq::EliminationOptions with_volume, without_volume;
  with_volume.alpha_n = without_volume.alpha_n = 0.8;
  with_volume.alpha_v = 0.8;
  without_volume.alpha_v = 0.0;
  const std::vector<double> e = aq::lineErrors(g, with_volume);
  const std::vector<double> n = aq::lineErrors(g, without_volume);
  // At the default weights Ev is a real part of E, not a tie-breaker.
  EXPECT_GT(e[0] - n[0], 0.1 * e[0]);
  EXPECT_NE(aq::eliminateLines(g, with_volume).order, aq::eliminateLines(g, without_volume).order);
}

TEST(Elimination, RemovesLinesAcrossTheFlatDirectionFirst) {
  // Meridian lines (fixed u) are cheap: removing them stretches faces along the
  // parallels, where the torus is flattest. They must all go before any parallel.
  const int parallels = 12, meridians = 48;
  const aq::LineGraph g = torusGraph(parallels, meridians);
  const aq::EliminationSequence seq = aq::eliminateLines(g);
  ASSERT_FALSE(seq.order.empty());
  int first_parallel = -1;
  for (size_t i = 0; i < seq.order.size(); ++i)
    if (g.lines[seq.order[i]].family == 0) {
      first_parallel = static_cast<int>(i);
      break;
    }
  const int meridians_removed_first = first_parallel < 0 ? int(seq.order.size()) : first_parallel;
  EXPECT_GE(meridians_removed_first, meridians / 2);
  // Every prefix count is an exact count of surviving crossings.
  EXPECT_EQ(seq.vertex_count.front(), parallels * meridians);
  for (size_t i = 1; i < seq.vertex_count.size(); ++i)
    EXPECT_LT(seq.vertex_count[i], seq.vertex_count[i - 1]);
  for (size_t p = 0; p < seq.vertex_count.size(); p += 7) {
    const std::vector<char> keep =
        seq.keepMask(static_cast<int>(p), static_cast<int>(g.lines.size()));
    int kp = 0, km = 0;
    for (int l = 0; l < parallels; ++l) kp += keep[l];
    for (int l = parallels; l < parallels + meridians; ++l) km += keep[l];
    EXPECT_EQ(seq.vertex_count[p], kp * km) << "prefix " << p;
  }
}

TEST(Elimination, GuardsKeepClosedLinesCrossedAndFacesBounded) {
  const aq::LineGraph g = torusGraph(8, 8);
  aq::EliminationOptions options;
  options.max_aspect = 0;  // aspect guard off: only the crossing guard limits
  const aq::EliminationSequence seq = aq::eliminateLines(g, options);
  const std::vector<char> keep = seq.keepMask(static_cast<int>(seq.order.size()), 16);
  int kp = 0, km = 0;
  for (int l = 0; l < 8; ++l) kp += keep[l];
  for (int l = 8; l < 16; ++l) km += keep[l];
  EXPECT_EQ(kp, options.min_closed_crossings);
  EXPECT_EQ(km, options.min_closed_crossings);
  EXPECT_GT(seq.blocked, 0);

  // With the aspect guard, far fewer removals are possible on an isotropic grid.
  aq::EliminationOptions strict;
  strict.max_aspect = 1.5;
  const aq::EliminationSequence limited = aq::eliminateLines(g, strict);
  EXPECT_LT(limited.order.size(), seq.order.size());
}

TEST(Elimination, PrefixForTargetAndDeterminism) {
  const aq::LineGraph g = torusGraph(20, 40);
  const aq::EliminationSequence a = aq::eliminateLines(g);
  const aq::EliminationSequence b = aq::eliminateLines(g);
  EXPECT_EQ(a.order, b.order);
  const int p = a.prefixForTarget(300);
  for (int count : a.vertex_count)
    EXPECT_GE(std::abs(count - 300), std::abs(a.vertex_count[p] - 300));
  EXPECT_EQ(a.prefixForTarget(1000000), 0);
  EXPECT_EQ(a.keepMask(0, 60), std::vector<char>(60, 1));
}

TEST(Elimination, BoundaryLinesAreNeverRemoved) {
  aq::LineGraph g = torusGraph(10, 10);
  for (int l = 0; l < 10; ++l) g.lines[l].removable = false;
  const aq::EliminationSequence seq = aq::eliminateLines(g);
  for (int l : seq.order) EXPECT_GE(l, 10);
}

// Lines along a crease for at least kCreaseLineShare of their length go
// last, after every other line the guards let go; a line that only touches a
// crease is an ordinary line.
TEST(Elimination, LinesAlongCreasesAreRemovedLast) {
  const std::vector<int> along = {2, 23, 47}, touching = {5, 31};
  auto graph = [&](bool mark_touching) {
    aq::LineGraph g = torusGraph(20, 40);
    for (aq::DenseLine& line : g.lines)  // geometry: the polygon through its nodes
      for (int n : line.nodes) {
        aq::LinePoint point;
        point.position = g.nodes[n].position;
        line.points.push_back(point);
      }
    for (int l : along) {
      g.lines[l].crease = true;
      g.lines[l].crease_length = g.lines[l].length();
    }
    if (mark_touching)
      for (int l : touching) {
        g.lines[l].crease = true;
        g.lines[l].crease_length = 0.1 * g.lines[l].length();
      }
    return g;
  };
  // Guards loose enough that the crease lines can go once the others are gone.
  aq::EliminationOptions o;
  o.min_closed_crossings = 1;
  o.max_aspect = 0;
  const aq::LineGraph g = graph(true);
  const aq::EliminationSequence seq = aq::eliminateLines(g, o);
  int first_along = -1;
  for (int i = 0; i < static_cast<int>(seq.order.size()) && first_along < 0; ++i)
    if (std::count(along.begin(), along.end(), seq.order[i])) first_along = i;
  ASSERT_GE(first_along, 0);  // they do go, at the end
  // Nothing else was left that could go: after the first, only crease lines
  // and the lines their removal freed.
  EXPECT_GT(first_along, 40);
  for (int i = 0; i < first_along; ++i) EXPECT_FALSE(aq::followsCrease(g.lines[seq.order[i]]));
  for (int l : along) EXPECT_TRUE(aq::followsCrease(g.lines[l]));
  // The lines that only touch a crease are ordered as if they did not.
  EXPECT_EQ(seq.order, aq::eliminateLines(graph(false), o).order);
}

TEST(Elimination, MaxGapBoundsTheGapBetweenKeptLines) {
  // Meridians every 5° on one half of the torus, every 15° on the other.
  std::vector<double> us;
  for (int d = 0; d < 180; d += 5) us.push_back(d * M_PI / 180);
  for (int d = 180; d < 360; d += 15) us.push_back(d * M_PI / 180);
  const int parallels = 12, meridians = static_cast<int>(us.size());
  const aq::LineGraph g = torusGraph(parallels, us);
  aq::EliminationOptions options;
  options.max_aspect = 0;
  // The outer equator has radius 2.5: a 15° gap there is 0.654 long.
  options.max_gap = 0.7;
  const aq::EliminationSequence seq = aq::eliminateLines(g, options);
  // No gap between kept meridians exceeds the bound on the outer equator.
  const std::vector<char> keep =
      seq.keepMask(static_cast<int>(seq.order.size()), parallels + meridians);
  std::vector<double> kept;
  for (int m = 0; m < meridians; ++m)
    if (keep[parallels + m]) kept.push_back(us[m]);
  ASSERT_GE(kept.size(), 3u);
  for (size_t i = 0; i < kept.size(); ++i) {
    const double next = i + 1 < kept.size() ? kept[i + 1] : kept[0] + 2 * M_PI;
    EXPECT_LE(2 * 2.5 * std::sin((next - kept[i]) / 2), options.max_gap + 1e-9);
  }
  // Without the bound, more lines go.
  options.max_gap = 0;
  EXPECT_GT(aq::eliminateLines(g, options).order.size(), seq.order.size());
}

namespace {

// A unit square of n × n quads (two triangles each) with a square hole in the middle.
aq::TriangleMesh squareWithHole(int n) {
  const aq::TriangleMesh grid = aq::shapes::grid(n);
  aq::TriangleMesh out;
  std::vector<int> index(grid.numVertices(), -1);
  for (const auto& t : grid.triangles) {
    const aq::Vec3 c = (grid.positions[t[0]] + grid.positions[t[1]] + grid.positions[t[2]]) / 3.0;
    if (std::abs(c.x() - 0.5) < 0.12 && std::abs(c.y() - 0.5) < 0.12) continue;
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

// The square with a hole and dense lines at 45° to its sides.
struct DiagonalSquare {
  aq::TriangleMesh mesh = squareWithHole(40);
  aq::Topology topo{mesh};
  aq::test::QuadRun run = aq::test::runQuad(
      mesh,
      aq::test::analyticField(mesh, topo,
                              [](const aq::Vec3&, const aq::Vec3&) { return aq::Vec3(1, 1, 0); }),
      0.04);
};

}  // namespace

TEST(Elimination, CellGuardKeepsEveryPrefixADiskMeshWithExactCounts) {
  // Lines at 45° to the square's sides, dense: without the guard the greedy
  // order swallows the hole into a cell (an annulus) long before it ends.
  const DiagonalSquare square;
  const aq::TriangleMesh& m = square.mesh;
  const aq::Topology& topo = square.topo;
  const aq::test::QuadRun& run = square.run;
  ASSERT_TRUE(run.check.valid());
  ASSERT_EQ(run.check.euler_characteristic, 0);
  ASSERT_EQ(run.check.boundary_loops, 2);
  aq::ExtractOptions record;
  record.record_cells = true;
  const aq::Extraction dense = aq::extractMesh(run.graph, {}, record);
  const aq::CellDefects defects = aq::findCellDefects(run.graph, m, topo, dense);
  EXPECT_EQ(defects.count, 0);
  auto prefixesValid = [&](const aq::EliminationSequence& seq, bool check_counts) {
    int valid = 0, checked = 0;
    for (int p = 0; p <= static_cast<int>(seq.order.size()); p += 3) {
      const aq::Extraction e = aq::extractMesh(run.graph, seq.keepMask(p, run.graph.lines.size()));
      const aq::PolygonMeshCheck c = aq::checkPolygonMesh(e.mesh);
      const bool ok = c.valid() && c.euler_characteristic == 0 && c.boundary_loops == 2 &&
                      c.components == 1;
      valid += ok;
      if (!ok && check_counts) ADD_FAILURE() << "prefix " << p << " of " << seq.order.size() << ": valid " << c.valid() << " chi " << c.euler_characteristic << " loops " << c.boundary_loops << " comps " << c.components << " nmv " << c.nonmanifold_vertices << " nme " << c.nonmanifold_edges << " deg " << c.degenerate_faces;
      ++checked;
      if (check_counts) {
        EXPECT_EQ(seq.vertex_count[p], e.mesh.numVertices()) << "prefix " << p;
      }
    }
    return std::pair<int, int>{valid, checked};
  };
  aq::EliminationOptions guarded;
  guarded.cells = &dense.cells;
  guarded.bad_cells = &defects.bad;
  const aq::EliminationSequence seq = aq::eliminateLines(run.graph, guarded);
  ASSERT_GT(seq.order.size(), 20u);
  const auto [valid, checked] = prefixesValid(seq, true);
  EXPECT_EQ(valid, checked);
  // The same order without the guard loses the hole at some prefix.
  const aq::EliminationSequence free_order = aq::eliminateLines(run.graph);
  const auto [free_valid, free_checked] = prefixesValid(free_order, false);
  EXPECT_LT(free_valid, free_checked);
}

TEST(Elimination, TheBulgeCostIsZeroOnAPlane) {
  // Every joined cell of a flat square lies in its plane: the bulge cost
  // changes nothing, whatever its weight (it is priced on the real cells).
  const DiagonalSquare square;
  const aq::TriangleMesh& m = square.mesh;
  const aq::Topology& topo = square.topo;
  const aq::test::QuadRun& run = square.run;
  aq::ExtractOptions record;
  record.record_cells = true;
  const aq::Extraction dense = aq::extractMesh(run.graph, {}, record);
  const aq::CellDefects defects = aq::findCellDefects(run.graph, m, topo, dense);
  aq::EliminationOptions guarded;
  guarded.cells = &dense.cells;
  guarded.bad_cells = &defects.bad;
  const aq::EliminationSequence free_order = aq::eliminateLines(run.graph, guarded);
  guarded.bulge_cost = 10.0;
  const aq::EliminationSequence priced = aq::eliminateLines(run.graph, guarded);
  ASSERT_GT(free_order.order.size(), 20u);
  EXPECT_EQ(priced.order, free_order.order);
  EXPECT_EQ(priced.vertex_count, free_order.vertex_count);
}

TEST(Elimination, LinePiecesAreRemovedOneByOneWithExactCountsAndTJunctions) {
  // The square with a hole and lines at 45°, each line cut into pieces of
  // 0.3 (about 7 spacings): the mesh of all pieces is the mesh of the whole
  // lines (a joint is never a vertex), and every prefix of the guarded order
  // is a valid mesh whose vertex count the sequence knows, also where a piece
  // went and its neighbour stayed (a T at the neighbour's last crossing).
  const DiagonalSquare square;
  const aq::TriangleMesh& m = square.mesh;
  const aq::Topology& topo = square.topo;
  const aq::test::QuadRun& run = square.run;
  const int whole_lines = static_cast<int>(run.graph.lines.size());
  const int interior_lines = run.graph.numInteriorLines();
  aq::LineGraph cut = run.graph;
  const int joints = aq::cutLinesIntoPieces(&cut, 0.3);
  ASSERT_GT(joints, 20);
  EXPECT_EQ(static_cast<int>(cut.lines.size()), whole_lines + joints);
  EXPECT_EQ(cut.numInteriorLines(), interior_lines);
  EXPECT_TRUE(aq::checkLineGraph(cut).valid());
  for (const aq::DenseLine& line : cut.lines)
    if (line.first_piece >= 0) {
      EXPECT_LE(line.length(), 0.3 * 1.5 + 0.1);
    }
  aq::ExtractOptions record;
  record.record_cells = true;
  const aq::Extraction dense = aq::extractMesh(cut, {}, record);
  EXPECT_EQ(dense.mesh.numVertices(), run.extraction.mesh.numVertices());
  EXPECT_EQ(dense.mesh.numFaces(), run.extraction.mesh.numFaces());
  const aq::CellDefects defects = aq::findCellDefects(cut, m, topo, dense);
  aq::EliminationOptions guarded;
  guarded.cells = &dense.cells;
  guarded.bad_cells = &defects.bad;
  const aq::EliminationSequence seq = aq::eliminateLines(cut, guarded);
  ASSERT_GT(seq.order.size(), 40u);
  int with_t = 0;
  for (int p = 0; p <= static_cast<int>(seq.order.size()); p += 3) {
    const std::vector<char> keep = seq.keepMask(p, cut.lines.size());
    const aq::Extraction e = aq::extractMesh(cut, keep);
    const aq::PolygonMeshCheck c = aq::checkPolygonMesh(e.mesh);
    EXPECT_TRUE(c.valid() && c.euler_characteristic == 0 && c.boundary_loops == 2 &&
                c.components == 1)
        << "prefix " << p;
    EXPECT_EQ(seq.vertex_count[p], e.mesh.numVertices()) << "prefix " << p;
    // A joint between a kept and a removed piece.
    for (const aq::LineNode& node : cut.nodes)
      if (node.kind == aq::NodeKind::Joint && keep[node.lines[0]] != keep[node.lines[1]]) {
        ++with_t;
        break;
      }
  }
  EXPECT_GT(with_t, 0);
}
