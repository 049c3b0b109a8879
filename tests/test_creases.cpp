// Creases (creases.h) on shapes whose creases are known: a cube (12 creases,
// 8 corners), a capped cylinder (two circular creases), smooth shapes (none);
// their map onto a refinement; and the pipeline keeping a cube's edges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "creases.h"
#include "errors.h"
#include "io.h"
#include "metrics.h"
#include "pipeline.h"
#include "shapes.h"
#include "test_util.h"
#include "topology.h"
#include "working_mesh.h"

namespace {

aq::TriangleMesh weldedCube(int n) { return aq::shapes::cube(n); }

TEST(Creases, CubeHasTwelveCreasesAndEightCorners) {
  const aq::TriangleMesh m = weldedCube(6);
  const aq::Topology topo(m);
  const aq::Creases c = aq::detectCreases(m, topo);
  EXPECT_EQ(c.curves.size(), 12u);
  EXPECT_EQ(c.corners.size(), 8u);
  EXPECT_TRUE(c.dart_ends.empty());
  EXPECT_NEAR(c.length, 12.0, 1e-9);
  for (const aq::CreaseCurve& curve : c.curves) {
    EXPECT_FALSE(curve.closed);
    EXPECT_EQ(curve.vertices.size(), 7u);  // 6 edges per cube edge
    EXPECT_NEAR(curve.length, 1.0, 1e-9);
  }
  // Off: nothing.
  aq::CreaseOptions off;
  off.angle = 0;
  EXPECT_TRUE(aq::detectCreases(m, topo, off).empty());
}

TEST(Creases, CylinderCapsAreTwoClosedCreases) {
  // The rims are creases (90°), the side's facets (360° / 48 = 7.5°) and the
  // disks' rings are not.
  const aq::TriangleMesh m = aq::shapes::cappedCylinder(0.5, 1.0, 48, 12, 6);
  const aq::Topology topo(m);
  ASSERT_TRUE(topo.boundaryLoops().empty());
  const aq::Creases c = aq::detectCreases(m, topo);
  ASSERT_EQ(c.curves.size(), 2u);
  for (const aq::CreaseCurve& curve : c.curves) {
    EXPECT_TRUE(curve.closed);
    EXPECT_EQ(curve.vertices.size(), 48u);
  }
  EXPECT_TRUE(c.corners.empty());
}

TEST(Creases, SmoothShapesHaveNone) {
  for (const aq::TriangleMesh& m : {aq::shapes::icosphere(3), aq::shapes::torus(2.0, 0.5, 64, 24),
                                    aq::shapes::ellipsoid(1.0, 0.6, 0.3, 3)}) {
    const aq::Topology topo(m);
    EXPECT_TRUE(aq::detectCreases(m, topo).empty());
  }
}

// A V-groove across a flat square (0.1 wide, 0.05 deep): three creases
// over the two faces of each edge, none at a scale of 0.25, where the
// groove bends there and back; the cube's edges stay creases at that scale.
TEST(Creases, AGrooveNarrowerThanTheScaleIsNoCrease) {
  aq::TriangleMesh groove = aq::shapes::grid(20);
  for (aq::Vec3& q : groove.positions)
    if (std::abs(q.x() - 0.5) < 1e-9) q.z() = -0.05;
  const aq::Topology topo(groove);
  aq::CreaseOptions o;
  EXPECT_EQ(aq::detectCreases(groove, topo, o).curves.size(), 3u);
  o.scale = 0.25;
  EXPECT_TRUE(aq::detectCreases(groove, topo, o).empty());
  const aq::TriangleMesh cube = weldedCube(12);
  const aq::Creases at_scale = aq::detectCreases(cube, aq::Topology(cube), o);
  EXPECT_EQ(at_scale.curves.size(), 12u);
  EXPECT_EQ(at_scale.corners.size(), 8u);
}

// A unit sphere of 20480 triangles with normal noise (σ 0.8 % of its radius,
// a fifth of an edge): over the two faces of each edge the noise makes
// creases; at a scale of three edges none (a sphere has none).
TEST(Creases, ANoisySphereHasNoneAtAScaleAboveItsNoise) {
  aq::TriangleMesh sphere = aq::shapes::icosphere(5);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.008);
  for (aq::Vec3& q : sphere.positions) q *= 1 + noise(rng);
  const aq::Topology topo(sphere);
  aq::CreaseOptions o;
  EXPECT_GT(aq::detectCreases(sphere, topo, o).curves.size(), 100u);
  o.scale = 0.1;
  EXPECT_TRUE(aq::detectCreases(sphere, topo, o).empty());
}

// The file's marked edges land on the cleaned mesh's edges whichever way a
// segment runs, on its boundary too (a boundary vertex has no outgoing
// halfedge along one of its boundary edges), and within the tolerance only.
TEST(Creases, MarkedSegmentsFindTheirEdgesEitherWay) {
  const aq::TriangleMesh square = aq::shapes::grid(2);
  const aq::Topology topo(square);
  const aq::Vec3 a(0, 0, 0), b(0.5, 0, 0), c(0.5, 0.5, 0), hair(0, 1e-9, 0);
  for (const auto& segment :
       {std::array<aq::Vec3, 2>{a, b}, std::array<aq::Vec3, 2>{b, a},
        std::array<aq::Vec3, 2>{b + hair, c}, std::array<aq::Vec3, 2>{c, b}}) {
    const std::vector<char> marked = aq::edgesAtSegments(square, topo, {segment}, 1e-6);
    EXPECT_EQ(std::count(marked.begin(), marked.end(), 1), 1);
  }
  const std::vector<char> off =
      aq::edgesAtSegments(square, topo, {{a, b + aq::Vec3(0, 0.01, 0)}}, 1e-6);
  EXPECT_EQ(std::count(off.begin(), off.end(), 1), 0);
}

// The total length of the edges flagged in `edges`.
double flaggedLength(const aq::TriangleMesh& m, const aq::Topology& t,
                     const std::vector<char>& edges) {
  double length = 0;
  for (int e = 0; e < t.numEdges(); ++e)
    if (edges[e]) {
      const int h = t.edgeHalfedge(e);
      length += (m.positions[t.to(h)] - m.positions[t.from(h)]).norm();
    }
  return length;
}

TEST(Creases, MapOntoARefinement) {
  const aq::TriangleMesh m = weldedCube(2);
  const aq::Topology topo(m);
  const aq::Creases c = aq::detectCreases(m, topo);
  aq::WorkingMeshOptions wo;
  wo.max_edge = 0.1;
  const aq::WorkingMesh w = aq::refineLongEdges(m, topo, wo);
  const aq::Topology wt(w.mesh);
  const std::vector<char> edges = aq::creaseEdgesOf(wt, w.input_edge, c);
  EXPECT_NEAR(flaggedLength(w.mesh, wt, edges), 12.0, 1e-9);  // the same 12 edges, split
  // Tangents: along the cube's edges, zero at the 8 corners.
  const std::vector<aq::Vec3> t =
      aq::creaseTangents(w.mesh, wt, aq::creaseNetwork(w.mesh, wt, edges));
  int free_corners = 0;
  for (int v = 0; v < wt.numVertices(); ++v) {
    const aq::Vec3& p = w.mesh.positions[v];
    int on_faces = 0;
    for (int k = 0; k < 3; ++k) on_faces += p[k] == 0.0 || p[k] == 1.0;
    if (on_faces == 3) free_corners += t[v].norm() == 0.0;
    if (on_faces == 2 && t[v].norm() > 0) {
      // One coordinate varies along the edge: the tangent is that axis.
      EXPECT_NEAR(t[v].cwiseAbs().maxCoeff(), 1.0, 1e-9);
    }
  }
  EXPECT_EQ(free_corners, 8);
  // A nested subdivision of the working mesh (faces 4f..4f+3 in f) carries them on.
  aq::TriangleMesh r;
  r.positions = w.mesh.positions;
  for (int e = 0; e < wt.numEdges(); ++e) {
    const int h = wt.edgeHalfedge(e);
    r.positions.push_back(0.5 * (w.mesh.positions[wt.from(h)] + w.mesh.positions[wt.to(h)]));
  }
  const int n = w.mesh.numVertices();
  for (int f = 0; f < w.mesh.numFaces(); ++f) {
    const auto& t = w.mesh.triangles[f];
    const int ab = n + wt.edge(3 * f), bc = n + wt.edge(3 * f + 1), ca = n + wt.edge(3 * f + 2);
    for (const std::array<int, 3>& q :
         {std::array<int, 3>{t[0], ab, ca}, {ab, t[1], bc}, {ca, bc, t[2]}, {ab, bc, ca}})
      r.triangles.push_back(q);
  }
  const aq::Topology rt(r);
  std::vector<int> parent(r.numFaces());
  for (int f = 0; f < r.numFaces(); ++f) parent[f] = f / 4;
  EXPECT_NEAR(flaggedLength(r, rt, aq::subdividedCreaseEdges(rt, parent, wt, edges)), 12.0, 1e-9);
}

// The working mesh flips edges between coplanar faces, and its faces then
// straddle two input faces: the faces beside a crease need not come from the
// input faces beside it. On a thin slab's sides (slivers 12 times as long as
// they are wide) the creases read off the faces' origins broke into pieces
// with 105 loose ends.
TEST(Creases, FlippedWorkingFacesKeepEveryCreaseEdge) {
  aq::TriangleMesh m = weldedCube(12);
  for (aq::Vec3& q : m.positions) q.z() *= 0.15;
  const aq::Topology topo(m);
  const aq::Creases c = aq::detectCreases(m, topo);
  ASSERT_EQ(c.curves.size(), 12u);
  aq::WorkingMeshOptions wo;
  wo.max_edge = 0.03;
  const aq::WorkingMesh w = aq::refineLongEdges(m, topo, wo);
  const aq::Topology wt(w.mesh);
  const std::vector<char> edges = aq::creaseEdgesOf(wt, w.input_edge, c);
  EXPECT_NEAR(flaggedLength(w.mesh, wt, edges), 8.0 + 4 * 0.15, 1e-9);
  const aq::CreaseNetwork network = aq::creaseNetwork(w.mesh, wt, edges);
  int ends = 0, corners = 0;
  for (int v = 0; v < wt.numVertices(); ++v) {
    ends += network.outgoing(v).size() == 1;
    corners += network.corner[v];
  }
  EXPECT_EQ(ends, 0);
  EXPECT_EQ(corners, 8);
}

TEST(Creases, RejectsBadOptions) {
  const aq::TriangleMesh m = weldedCube(1);
  const aq::Topology topo(m);
  aq::CreaseOptions o;
  o.angle = -1;
  EXPECT_THROW(aq::detectCreases(m, topo, o), aq::InvalidInputError);
  o = aq::CreaseOptions();
  o.scale = -1;
  EXPECT_THROW(aq::detectCreases(m, topo, o), aq::InvalidInputError);
}

// Remeshes `shape` at `target_vertices` in both modes, with creases (35°) on
// and, where max_rms_ratio > 0, first off. Every run gives a valid polygon
// mesh with the Euler characteristic of a sphere and is checked further by
// check(pipeline, creases on); with creases the rms error is below
// max_rms_ratio times the one without.
void remeshWithCreases(const aq::TriangleMesh& shape, const char* name, int target_vertices,
                       double max_rms_ratio,
                       const std::function<void(const aq::Pipeline&, bool)>& check) {
  for (const aq::RemeshMode mode : {aq::RemeshMode::Anisotropic, aq::RemeshMode::Uniform}) {
    double rms[2] = {0, 0};
    for (int on = max_rms_ratio > 0 ? 0 : 1; on < 2; ++on) {
      SCOPED_TRACE(std::string(name) +
                   (mode == aq::RemeshMode::Anisotropic ? " anisotropic" : " uniform") +
                   (on ? ", creases on" : ", creases off"));
      aq::Pipeline p;
      p.loadSoup(shape, name);
      aq::RemeshOptions o;
      o.mode = mode;
      o.target_vertices = target_vertices;
      if (on) o.creases.angle = 35.0 * M_PI / 180.0;
      p.remesh(o);
      const aq::Statistics& s = p.statistics();
      EXPECT_EQ(s.output.euler_characteristic, 2);
      EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
      rms[on] = s.error.rms;
      check(p, on != 0);
    }
    if (max_rms_ratio > 0) {
      EXPECT_LT(rms[1], max_rms_ratio * rms[0]);
    }
  }
}

// Vertices of a remeshed unit cube on its edges: `on` lie on an edge to
// rounding (two coordinates 0 or 1 within 1e-12), `beside` within `near`
// of one but not on it.
struct CubeEdgeVertices {
  int on = 0, beside = 0;
};
CubeEdgeVertices cubeEdgeVertices(const std::vector<aq::Vec3>& positions, double near) {
  CubeEdgeVertices out;
  for (const aq::Vec3& q : positions) {
    int exact = 0, close = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = std::min(std::abs(q[k]), std::abs(q[k] - 1));
      exact += d < 1e-12;
      close += d < near;
    }
    out.on += exact >= 2;
    out.beside += close >= 2 && exact < 2;
  }
  return out;
}

// Output vertices on a corner of the unit cube.
int cubeCornerVertices(const std::vector<aq::Vec3>& positions) {
  int corners = 0;
  for (const aq::Vec3& q : positions) {
    int at = 0;
    for (int k = 0; k < 3; ++k) at += std::abs(q[k]) < 1e-9 || std::abs(q[k] - 1) < 1e-9;
    corners += at == 3;
  }
  return corners;
}

// The pipeline with creases on: the cube's edges are kept as output edges
// (crease points within 0.2 % of the diagonal of one), its corners are
// vertices, the output has the cube's topology, and it is closer to the cube
// than without creases, in both modes.
TEST(Creases, PipelineKeepsTheCubesEdges) {
  remeshWithCreases(aq::shapes::cube(12), "cube", 600, 0.5, [](const aq::Pipeline& p, bool on) {
    const aq::Statistics& s = p.statistics();
    EXPECT_EQ(s.output.components, 1);
    if (!on) {
      EXPECT_EQ(s.input.creases, 0);
      EXPECT_LT(s.quality.creases_kept, 0);
      return;
    }
    EXPECT_EQ(s.input.creases, 12);
    EXPECT_EQ(s.input.crease_corners, 8);
    EXPECT_GE(s.quality.creases_kept, 0.9);
    EXPECT_EQ(cubeCornerVertices(p.result().positions), 8);
    // Output vertices on the cube's edges lie on them (to rounding), none a hair beside.
    const CubeEdgeVertices edge = cubeEdgeVertices(p.result().positions, 1e-5);
    EXPECT_GT(edge.on, 8);
    EXPECT_EQ(edge.beside, 0);
  });
}

// A slab thinner than two output edges: the two creases along each side
// face are parallel and closer than the spacing, and the lines along them
// are set to neighbouring levels. Before, the shorter of each such pair was
// left out of the snapping (and the creases on the working mesh broke into
// pieces where its faces straddled two input faces): at 600 vertices 24 %
// (anisotropic) and 39 % (uniform) of the edges were kept; now 98 %.
TEST(Creases, PipelineKeepsAThinSlabsEdges) {
  aq::TriangleMesh slab = aq::shapes::cube(24);
  for (aq::Vec3& q : slab.positions) q.z() *= 0.08;
  for (const aq::RemeshMode mode : {aq::RemeshMode::Anisotropic, aq::RemeshMode::Uniform}) {
    SCOPED_TRACE(mode == aq::RemeshMode::Uniform ? "uniform" : "anisotropic");
    aq::Pipeline p;
    p.loadSoup(slab, "slab");
    aq::RemeshOptions o;
    o.mode = mode;
    o.target_vertices = 600;
    o.creases.angle = 35.0 * M_PI / 180.0;
    p.remesh(o);
    const aq::Statistics& s = p.statistics();
    EXPECT_EQ(s.input.creases, 12);
    EXPECT_GE(s.quality.creases_kept, 0.95);
    EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
    EXPECT_EQ(s.output.euler_characteristic, 2);
    EXPECT_NEAR(s.output.vertices, 600, 30);
  }
}

// Output vertices on a crease lie on it at other budgets too: where the
// coordinate across a crease changes slowly, the nodes of the line along it
// lay 2-5e-6 beside the cube's edges (1-5 of them at 550, 650, 700 and 800
// vertices, uniform), beyond the old snapping bound of 1e-4 of an edge.
TEST(Creases, CubeVerticesOnItsEdgesLieOnThemAtEveryBudget) {
  for (const int target : {550, 700, 800}) {
    aq::Pipeline p;
    p.loadSoup(aq::shapes::cube(12), "cube");
    aq::RemeshOptions o;
    o.mode = aq::RemeshMode::Uniform;
    o.target_vertices = target;
    o.creases.angle = 35.0 * M_PI / 180.0;
    p.remesh(o);
    EXPECT_EQ(cubeEdgeVertices(p.result().positions, 1e-4).beside, 0) << target;
    EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid()) << target;
  }
}

// At a corner the field is singular, and tracing ends the crease lines on
// the far side of the singular face there; the step from such an end to the
// corner lies in that face, and the ends join on the corner. Before, only
// ends that reached a regular face around the corner joined: at 300
// vertices anisotropically one of the cube's 8 corners was no output vertex
// (fandisk at 2000: 3 of its 22 corners, Hausdorff distance 0.0108; now 1
// and 0.0087).
TEST(Creases, CubeCornersAreVerticesAtACoarseBudget) {
  for (const aq::RemeshMode mode : {aq::RemeshMode::Anisotropic, aq::RemeshMode::Uniform}) {
    SCOPED_TRACE(mode == aq::RemeshMode::Uniform ? "uniform" : "anisotropic");
    aq::Pipeline p;
    p.loadSoup(aq::shapes::cube(12), "cube");
    aq::RemeshOptions o;
    o.mode = mode;
    o.target_vertices = 300;
    o.creases.angle = 35.0 * M_PI / 180.0;
    p.remesh(o);
    EXPECT_EQ(cubeCornerVertices(p.result().positions), 8);
    EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
    EXPECT_EQ(p.statistics().output.euler_characteristic, 2);
  }
}

// The same on a coarse cube at a small budget: every crease stage (field
// constraints, snapping, corner joins, crease lines) on a run small enough
// for the sanitizer build (the two tests around it are left to the native
// one); creases on only.
TEST(Creases, SmallCubeThroughEveryStage) {
  remeshWithCreases(aq::shapes::cube(6), "cube", 150, 0, [](const aq::Pipeline& p, bool) {
    const aq::Statistics& s = p.statistics();
    EXPECT_EQ(s.input.creases, 12);
    EXPECT_GE(s.quality.creases_kept, 0.8);
  });
}

// A capped cylinder (a puck): its two circular rims are kept, and the
// result is closer to it than without creases, in both modes.
TEST(Creases, PipelineKeepsThePucksRims) {
  remeshWithCreases(aq::shapes::cappedCylinder(0.5, 0.6, 64, 12, 10), "puck", 800, 0.8,
                    [](const aq::Pipeline& p, bool on) {
                      const aq::Statistics& s = p.statistics();
                      EXPECT_EQ(s.output.components, 1);
                      if (!on) return;
                      EXPECT_EQ(s.input.creases, 2);
                      // measured: 0.95 anisotropic, 0.81 uniform
                      EXPECT_GE(s.quality.creases_kept, 0.75);
                    });
}

// Remeshes the loaded model with creases at 35° and measures the result.
void remeshAndMeasure(aq::RemeshMode mode, int target_vertices, aq::Pipeline* p) {
  aq::RemeshOptions o;
  o.mode = mode;
  o.target_vertices = target_vertices;
  o.creases.angle = 35.0 * M_PI / 180.0;
  p->remesh(o);
  p->measure();
}

// An open sheet with two straight creases of 50° and 52° that leave its edge
// x = x0 nearly together (t·x0 apart) and part at slope t: flat below y = 0,
// a plane rising at 50° between y = 0 and y = t·x, a plane tilted along x
// above. The rows of vertices follow both creases.
aq::TriangleMesh partingCreases(double t, int n = 60, int m = 30, double x0 = 0.05) {
  aq::TriangleMesh mesh;
  const double rise = std::tan(50.0 * M_PI / 180.0);
  std::vector<std::vector<int>> rows;
  auto addRow = [&](const std::function<double(double)>& y_of) {
    std::vector<int> row;
    for (int i = 0; i <= n; ++i) {
      const double x = x0 + static_cast<double>(i) / n, y = y_of(x);
      const double z = y <= 0 ? 0 : y <= t * x ? y * rise : t * x * rise;
      row.push_back(static_cast<int>(mesh.positions.size()));
      mesh.positions.emplace_back(x, y, z);
    }
    rows.push_back(row);
  };
  for (int j = 0; j <= m; ++j) addRow([&](double) { return -1.0 + static_cast<double>(j) / m; });
  for (int j = 0; j < m; ++j)
    addRow([&](double x) { return t * x + (1.0 - t * x) * static_cast<double>(j) / (m - 1); });
  for (size_t j = 0; j + 1 < rows.size(); ++j)
    for (int i = 0; i < n; ++i) {
      const int a = rows[j][i], b = rows[j][i + 1], c = rows[j + 1][i + 1], d = rows[j + 1][i];
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    }
  return mesh;
}

// Two creases closer than the spacing near where they start (a dart that
// leaves a crease at a shallow angle, as on fandisk): no pair of levels lays
// lines along both there, so the shorter one is snapped only where it has
// parted from the other. Before, it was not snapped at all: uniformly at 800
// vertices about half the crease length was kept (0.50, 0.53 and 0.55 at
// slopes 0.2, 0.3 and 0.35), now 0.95, 0.89 and 1.00 (0.98 at 0.25 and 0.4
// either way); fandisk at 2000 anisotropically kept 0.951 of its creases with
// a Hausdorff distance of 0.0129, now 0.962 and 0.0108.
TEST(Creases, CreasesThatPartAtAShallowAngleAreBothKept) {
  for (const double slope : {0.2, 0.3, 0.35}) {
    SCOPED_TRACE("slope " + std::to_string(slope));
    aq::Pipeline p;
    p.loadSoup(partingCreases(slope), "parting creases");
    remeshAndMeasure(aq::RemeshMode::Uniform, 800, &p);
    const aq::Statistics& s = p.statistics();
    EXPECT_EQ(s.input.creases, 2);
    EXPECT_GE(s.quality.creases_kept, 0.85);
    EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
    EXPECT_EQ(s.output.euler_characteristic, 1);
    EXPECT_EQ(s.output.boundary_loops, 1);
    EXPECT_NEAR(s.output.vertices, 800, 40);
  }
}

// Fandisk, the CAD part of issue 16, anisotropically at 1000, 2000 and 4000
// vertices with creases at 35°: at least 95 % of its crease length within
// 0.2 % of the diagonal of an output edge, the input's topology, and at 2000
// the bounds on the distance to the input (RMS 0.0008, Hausdorff
// 0.009 of the diagonal). Measured: creases kept 0.977, 0.971 and 0.983;
// at 2000 RMS 0.00028 and Hausdorff 0.0087 (before trimmed snapping and
// corner steps: 0.951, RMS 0.00044, Hausdorff 0.0129).
TEST(Creases, FandiskKeepsItsCreasesAndCorners) {
  AQ_REQUIRE_SHARED_MODEL(path, "fandisk.obj");
  aq::Pipeline p;
  p.loadFile(path);
  for (const int target : {1000, 2000, 4000}) {
    SCOPED_TRACE(target);
    remeshAndMeasure(aq::RemeshMode::Anisotropic, target, &p);
    const aq::Statistics& s = p.statistics();
    EXPECT_EQ(s.input.creases, 37);
    EXPECT_GE(s.quality.creases_kept, 0.95);
    EXPECT_EQ(s.output.components, s.input.components);
    EXPECT_EQ(s.output.euler_characteristic, s.input.euler_characteristic);
    EXPECT_EQ(s.output.boundary_loops, s.input.boundary_loops);
    EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
    EXPECT_NEAR(s.output.vertices, target, 0.05 * target);
    if (target == 2000) {
      EXPECT_LE(s.error.rms, 0.0008);
      EXPECT_LE(s.error.hausdorff, 0.009);
    }
  }
}

// A printer part with a dense crease network (361 curves over the two faces
// of each edge, 276-290 at the output's scale), in both modes:
// * the crease lines joined at its corners leave each corner within one
//   face, so the cells along them are cut from the triangles under them and a
//   bad one is repaired where it is. Before, a joined end kept the mesh edge
//   of where it had ended (up to 1.5 edges from the corner) and every repair
//   of the part failed: uniformly at 2000 it came back as its own coarsened
//   triangles (1384 vertices, 100 % of its area repaired);
// * anisotropically, creases are snapped over the output's spacing, so the
//   crease lines (never removed) leave room for the target: over the dense
//   spacing they held 1965 vertices at 1000.
TEST(Creases, APrinterPartWithCreasesIsRepairedWhereItIsAndMeetsItsTarget) {
  AQ_REQUIRE_SHARED_MODEL(path, "prusa_x_end_idler.obj");
  aq::Pipeline p;
  p.loadFile(path);
  for (const auto& [mode, target] :
       {std::pair{aq::RemeshMode::Uniform, 2000}, std::pair{aq::RemeshMode::Anisotropic, 1000}}) {
    SCOPED_TRACE(mode == aq::RemeshMode::Uniform ? "uniform" : "anisotropic");
    aq::RemeshOptions o;
    o.mode = mode;
    o.target_vertices = target;
    o.creases.angle = 35.0 * M_PI / 180.0;
    p.remesh(o);
    const aq::Statistics& s = p.statistics();
    EXPECT_GT(s.input.creases, 250);
    EXPECT_EQ(s.output.components, s.input.components);
    EXPECT_EQ(s.output.euler_characteristic, s.input.euler_characteristic);
    EXPECT_EQ(s.output.boundary_loops, s.input.boundary_loops);
    EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
    // With every crease on the working mesh (FlippedWorkingFacesKeepEveryCreaseEdge) the
    // uniform run at 2000 keeps 46 % of the creases instead of 30 %, with RMS 0.0032
    // instead of 0.0042 and Hausdorff 0.027 instead of 0.041, and repairs 12 % of the
    // area instead of 6 %.
    EXPECT_LT(s.output.repaired_area_fraction, 0.15) << s.output.note;
    EXPECT_GE(s.quality.quad_fraction, 0.9);
    EXPECT_NEAR(s.output.vertices, target, 0.05 * target) << s.output.note;
  }
}

// The genus-23 tray with creases at 4000 vertices, anisotropically: beside
// a crease two lines of the two families run on top of each other, crossing
// in every triangle, so those triangles cannot be cut consistently. The
// repair covers them whole. Before, every repair of the part failed on them
// and it came back as its own coarsened triangles (1610 vertices, RMS 3.3x
// the result without creases).
TEST(Creases, TrianglesThatCannotBeCutAreRepairedWhole) {
  AQ_REQUIRE_SHARED_MODEL(path, "trimesh_tray_bottom.obj");
  aq::Pipeline p;
  p.loadFile(path);
  aq::RemeshOptions o;
  o.target_vertices = 4000;
  o.creases.angle = 35.0 * M_PI / 180.0;
  p.remesh(o);
  const aq::Statistics& s = p.statistics();
  EXPECT_EQ(s.output.euler_characteristic, s.input.euler_characteristic);
  EXPECT_EQ(s.output.boundary_loops, s.input.boundary_loops);
  EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
  EXPECT_LT(s.output.repaired_area_fraction, 0.1) << s.output.note;
  EXPECT_GE(s.quality.quad_fraction, 0.9);
  EXPECT_NEAR(s.output.vertices, 4000, 0.05 * 4000) << s.output.note;
}

// A strip folded by 20° (below the crease angle) whose halves are in two
// OBJ smoothing groups: the file marks the fold, and it is a crease whose
// line the output keeps; without the groups there is none, and creases off
// leave the marks unused.
TEST(Creases, TheFileMarksAFoldSharperThanItsAngle) {
  const int n = 12;
  auto strip = [&](bool groups) {
    std::string text;
    const double a = 20 * M_PI / 180.0;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= 2 * n; ++i) {
        const double x = double(i - n) / n, y = double(j) / n;
        const double fx = x <= 0 ? x : x * std::cos(a), fz = x <= 0 ? 0 : x * std::sin(a);
        text +=
            "v " + std::to_string(fx) + " " + std::to_string(y) + " " + std::to_string(fz) + "\n";
      }
    auto id = [&](int i, int j) { return std::to_string(j * (2 * n + 1) + i + 1); };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < 2 * n; ++i) {
        if (groups) text += i < n ? "s 1\n" : "s 2\n";
        text += "f " + id(i, j) + " " + id(i + 1, j) + " " + id(i + 1, j + 1) + "\n";
        text += "f " + id(i, j) + " " + id(i + 1, j + 1) + " " + id(i, j + 1) + "\n";
      }
    return std::vector<uint8_t>(text.begin(), text.end());
  };
  for (const bool groups : {true, false})
    for (const double angle : {35.0, 0.0}) {
      SCOPED_TRACE(std::string(groups ? "groups" : "no groups") +
                   (angle > 0 ? ", creases on" : ", off"));
      aq::Pipeline p;
      p.load(strip(groups), aq::MeshFormat::Obj, "fold.obj");
      EXPECT_EQ(p.statistics().input.marked_edges, groups ? n : 0);
      aq::RemeshOptions o;
      o.target_vertices = 400;
      o.creases.angle = angle * M_PI / 180.0;
      p.remesh(o);
      const aq::Statistics& s = p.statistics();
      EXPECT_EQ(s.input.creases, groups && angle > 0 ? 1 : 0);
      if (s.input.creases == 1) {
        EXPECT_GE(s.quality.creases_kept, 0.9);
      }
      EXPECT_TRUE(aq::checkPolygonMesh(p.result()).valid());
    }
}

}  // namespace
