// Quality metrics and the AABB tree against known answers: analytic offsets
// of spheres and planes, hand-made quad meshes (cube, torus and cylinder
// grids) and exhaustive closest-point search.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aabb_tree.h"
#include "clean.h"
#include "errors.h"
#include "metrics.h"
#include "shapes.h"
#include "test_util.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;

double bruteForceSquaredDistance(const TriangleMesh& mesh, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    const Vec3 q =
        closestPointOnTriangle(p, mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]);
    best = std::min(best, (q - p).squaredNorm());
  }
  return best;
}

double diagonalOf(const TriangleMesh& mesh) { return boundingBox(mesh.positions).diagonal(); }

// Quad grid of the unit square in the plane z, n x n cells.
PolygonMesh quadGrid(int n, double z) {
  PolygonMesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) mesh.positions.emplace_back(double(i) / n, double(j) / n, z);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      mesh.addFace({a, a + 1, a + n + 2, a + n + 1});
    }
  return mesh;
}

PolygonMesh cube() {
  PolygonMesh mesh;
  for (int i = 0; i < 8; ++i) mesh.positions.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  // Outward-facing quads (counter-clockwise seen from outside).
  for (const std::vector<int>& f : std::vector<std::vector<int>>{
           {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}})
    mesh.addFace(f);
  return mesh;
}

Vec3 torusPoint(double R, double r, double u, double v) {
  return Vec3((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
              r * std::sin(v));
}

// Quads along the parameter lines of the torus: parallels (u) and meridians (v).
PolygonMesh torusQuads(double R, double r, int nu, int nv) {
  PolygonMesh mesh;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      mesh.positions.push_back(torusPoint(R, r, 2 * kPi * i / nu, 2 * kPi * j / nv));
  auto id = [&](int i, int j) { return (i % nu) * nv + j % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      mesh.addFace({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  return mesh;
}

// Analytic principal frame of shapes::torus(R, r, nu, nv): k1 = 1/r along the
// meridian (v), k2 = cos v / (R + r cos v) along the parallel (u).
void torusCurvature(double R, double r, int nu, int nv, std::vector<Vec3>& d1,
                    std::vector<double>& k1, std::vector<double>& k2) {
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      d1.emplace_back(-std::sin(v) * std::cos(u), -std::sin(v) * std::sin(u), std::cos(v));
      k1.push_back(1 / r);
      k2.push_back(std::cos(v) / (R + r * std::cos(v)));
    }
}

// Diamond quads on the cylinder of radius rad: edges along the helices at ±45° to
// the axis, i.e. 45° from both principal directions. Vertices at arc length
// s = m a, height z = n a with m + n even; a = π rad / N so the lattice closes.
PolygonMesh cylinderDiamonds(double rad, int N, int rows) {
  PolygonMesh mesh;
  const double a = kPi * rad / N;
  // Row n holds the N vertices m = 2k + (n mod 2).
  auto id = [&](int m, int n) { return n * N + (((m % (2 * N)) + 2 * N) % (2 * N)) / 2; };
  for (int n = 0; n <= rows; ++n)
    for (int k = 0; k < N; ++k) {
      const int m = 2 * k + (n % 2);
      const double u = m * a / rad;
      mesh.positions.emplace_back(rad * std::cos(u), rad * std::sin(u), n * a);
    }
  for (int n = 0; n + 2 <= rows; ++n)
    for (int k = 0; k < N; ++k) {
      const int m = 2 * k + (n % 2);
      mesh.addFace({id(m, n), id(m + 1, n + 1), id(m, n + 2), id(m - 1, n + 1)});
    }
  return mesh;
}

// ---- closest points and the tree ---------------------------------------------------

TEST(MetricsClosestPoint, TriangleRegions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Vec3 bary;
  EXPECT_TRUE(
      closestPointOnTriangle(Vec3(0.2, 0.2, 3), a, b, c, &bary).isApprox(Vec3(0.2, 0.2, 0)));
  EXPECT_NEAR(bary.sum(), 1.0, 1e-15);
  EXPECT_NEAR(bary[1], 0.2, 1e-15);
  EXPECT_TRUE(closestPointOnTriangle(Vec3(-1, -1, 1), a, b, c).isApprox(a));
  EXPECT_TRUE(closestPointOnTriangle(Vec3(2, -1, 0), a, b, c).isApprox(b));
  EXPECT_TRUE(closestPointOnTriangle(Vec3(0.5, -2, 0), a, b, c).isApprox(Vec3(0.5, 0, 0)));
  EXPECT_TRUE(closestPointOnTriangle(Vec3(1, 1, 0), a, b, c, &bary).isApprox(Vec3(0.5, 0.5, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0, 0.5, 0.5)));
  // Degenerate triangles: a segment and a point.
  const Vec3 q = closestPointOnTriangle(Vec3(0.5, 1, 0), a, b, Vec3(2, 0, 0), &bary);
  EXPECT_TRUE(q.isApprox(Vec3(0.5, 0, 0)));
  EXPECT_TRUE(bary.allFinite());
  EXPECT_TRUE(closestPointOnTriangle(Vec3(1, 1, 1), a, a, a).isApprox(a));
}

TEST(MetricsAabbTree, MatchesBruteForce) {
  TriangleMesh mesh = shapes::torus(1.0, 0.3, 40, 16);
  const TriangleMesh ell = shapes::ellipsoid(0.5, 0.2, 0.8, 2);
  for (const auto& t : ell.triangles) {  // a second component, overlapping the first
    const int o = mesh.numVertices();
    mesh.triangles.push_back({t[0] + o, t[1] + o, t[2] + o});
  }
  for (const Vec3& p : ell.positions) mesh.positions.push_back(p);
  const AabbTree tree(mesh);
  EXPECT_EQ(tree.numTriangles(), mesh.numFaces());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-1.6, 1.6);
  std::uniform_int_distribution<int> face(-1, mesh.numFaces() - 1);
  for (int k = 0; k < 2000; ++k) {
    const Vec3 p(coord(rng), coord(rng), coord(rng) * 0.7);
    const ClosestPoint c = tree.closestPoint(p, face(rng));  // any hint gives the same answer
    ASSERT_GE(c.face, 0);
    EXPECT_DOUBLE_EQ(c.squared_distance, bruteForceSquaredDistance(mesh, p)) << k;
    const auto& t = mesh.triangles[c.face];
    const Vec3 from_bary = c.barycentric[0] * mesh.positions[t[0]] +
                           c.barycentric[1] * mesh.positions[t[1]] +
                           c.barycentric[2] * mesh.positions[t[2]];
    EXPECT_LT((from_bary - c.point).norm(), 1e-12);
    EXPECT_NEAR((c.point - p).squaredNorm(), c.squared_distance, 1e-15);
  }
}

TEST(MetricsAabbTree, DegenerateAndEmpty) {
  TriangleMesh mesh;
  mesh.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(0, 0, 0)};
  mesh.triangles = {{0, 1, 2}, {0, 3, 1}};  // a sliver and a triangle with a repeated point
  const AabbTree tree(mesh);
  const ClosestPoint c = tree.closestPoint(Vec3(1.5, 2, 0));
  EXPECT_NEAR(c.distance(), 2.0, 1e-15);
  EXPECT_EQ(AabbTree().closestPoint(Vec3::Zero()).face, -1);
  TriangleMesh bad = mesh;
  bad.triangles.push_back({0, 1, 9});
  EXPECT_THROW(AabbTree{bad}, InvalidInputError);
  bad = mesh;
  bad.positions[0].x() = std::nan("");
  EXPECT_THROW(AabbTree{bad}, InvalidInputError);
}

// ---- two-sided distance ---------------------------------------------------------------

TEST(MetricsDistance, IcosphereToItselfIsZero) {
  const TriangleMesh sphere = shapes::icosphere(5);
  const DistanceReport d = measureDistance(sphere, toPolygonMesh(sphere));
  EXPECT_LT(d.hausdorff, 1e-12);
  EXPECT_LT(d.mean, 1e-12);
  EXPECT_LT(d.rms, 1e-12);
  EXPECT_NEAR(d.diagonal, diagonalOf(sphere), 1e-15);
  EXPECT_EQ(d.output_to_input.samples, DistanceOptions().samples_per_side + sphere.numVertices());
}

TEST(MetricsDistance, ScaledSphere) {
  const TriangleMesh sphere = shapes::icosphere(5);
  TriangleMesh scaled = sphere;
  for (Vec3& p : scaled.positions) p *= 1.01;
  const double diag = diagonalOf(sphere);
  const DistanceReport d = measureDistance(sphere, toPolygonMesh(scaled));
  // Facets of the two meshes are parallel, 0.01 apart (less a sagitta of ~1e-4 relative).
  EXPECT_NEAR(d.hausdorff * diag, 0.01, 1e-4);
  EXPECT_NEAR(d.mean * diag, 0.01, 1e-4);
  EXPECT_NEAR(d.rms * diag, 0.01, 1e-4);
  EXPECT_NEAR(d.output_to_input.mean * diag, 0.01, 1e-4);
  EXPECT_NEAR(d.input_to_output.mean * diag, 0.01, 1e-4);
}

TEST(MetricsDistance, TranslatedGrid) {
  const TriangleMesh grid = shapes::grid(20);
  const DistanceReport d = measureDistance(grid, quadGrid(7, 0.1));
  const double expected = 0.1 / std::sqrt(2.0);  // the flat unit square has diagonal √2
  EXPECT_NEAR(d.hausdorff, expected, 1e-12);
  EXPECT_NEAR(d.mean, expected, 1e-12);
  EXPECT_NEAR(d.rms, expected, 1e-12);
}

TEST(MetricsDistance, OneSidedHalfSquare) {
  // Output covers x <= 0.5 of the input square: output -> input is 0, input ->
  // output is max(0, x - 0.5): max 0.5, mean 1/8, mean of squares 1/24.
  const TriangleMesh grid = shapes::grid(16);
  PolygonMesh half = quadGrid(16, 0.0);
  PolygonMesh left;
  left.positions = half.positions;
  for (int f = 0; f < half.numFaces(); ++f)
    if (half.positions[half.face(f)[1]].x() <= 0.5 + 1e-12)
      left.addFace(std::vector<int>(half.face(f), half.face(f) + 4));
  const double diag = std::sqrt(2.0);
  const DistanceReport d = measureDistance(grid, left);
  EXPECT_LT(d.output_to_input.max, 1e-12);
  EXPECT_NEAR(d.input_to_output.max * diag, 0.5, 1e-12);  // the vertices at x = 1
  EXPECT_NEAR(d.hausdorff * diag, 0.5, 1e-12);
  EXPECT_NEAR(d.input_to_output.mean * diag, 0.125, 0.002);
  EXPECT_NEAR(d.input_to_output.rms * diag, std::sqrt(1.0 / 24), 0.002);
  EXPECT_NEAR(d.mean * diag, 0.0625, 0.001);  // equal sample counts on both sides
}

TEST(MetricsDistance, DeterministicAndSeeded) {
  const TriangleMesh torus = shapes::torus(1.0, 0.3, 60, 20);
  const PolygonMesh coarse = torusQuads(1.0, 0.3, 24, 8);
  const DistanceReport a = measureDistance(torus, coarse);
  const DistanceReport b = measureDistance(torus, coarse);
  EXPECT_EQ(a.hausdorff, b.hausdorff);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.rms, b.rms);
  DistanceOptions other;
  other.seed = 12345;
  const DistanceReport c = measureDistance(torus, coarse, other);
  EXPECT_NE(a.mean, c.mean);
  EXPECT_NEAR(a.mean, c.mean, 0.02 * a.mean);  // a different seed changes only the noise
  EXPECT_GT(a.hausdorff, a.rms);
  EXPECT_GT(a.rms, a.mean);
}

TEST(MetricsDistance, VerticesOnly) {
  const TriangleMesh sphere = shapes::icosphere(3);
  TriangleMesh scaled = sphere;
  for (Vec3& p : scaled.positions) p *= 1.02;
  DistanceOptions options;
  options.samples_per_side = 0;
  const DistanceReport d = measureDistance(sphere, toPolygonMesh(scaled), options);
  EXPECT_GT(d.mean, 0);  // vertices stand in for the means
  EXPECT_EQ(d.output_to_input.samples, sphere.numVertices());
}

TEST(MetricsDistance, BadInput) {
  const TriangleMesh sphere = shapes::icosphere(1);
  EXPECT_THROW(measureDistance(TriangleMesh(), toPolygonMesh(sphere)), InvalidInputError);
  EXPECT_THROW(measureDistance(sphere, PolygonMesh()), InvalidInputError);
  PolygonMesh bad = toPolygonMesh(sphere);
  bad.indices[5] = 1000;
  EXPECT_THROW(measureDistance(sphere, bad), InvalidInputError);
  bad = toPolygonMesh(sphere);
  bad.offsets.back() += 1;
  EXPECT_THROW(measureDistance(sphere, bad), InvalidInputError);
  bad = toPolygonMesh(sphere);
  bad.positions[3].y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(measureDistance(sphere, bad), InvalidInputError);
  TriangleMesh point;
  point.positions = {Vec3(1, 1, 1), Vec3(1, 1, 1), Vec3(1, 1, 1)};
  point.triangles = {{0, 1, 2}};
  EXPECT_THROW(measureDistance(point, toPolygonMesh(point)), InvalidInputError);
  EXPECT_THROW(measureDistance(sphere, AabbTree(shapes::icosphere(2)), toPolygonMesh(sphere)),
               InvalidInputError);
}

TEST(MetricsDistance, DegenerateFacesDoNotCrash) {
  // An output whose faces are all collinear or repeat vertices: zero area, so its
  // vertices stand in for the area samples; faces of one or two corners are skipped.
  const TriangleMesh grid = shapes::grid(4);
  PolygonMesh out;
  out.positions = {Vec3(0, 0, 0.5), Vec3(1, 0, 0.5), Vec3(2, 0, 0.5), Vec3(0.5, 0.5, 0.5)};
  out.addFace({0, 1, 2});
  out.addFace({0, 0, 1, 1});
  out.addFace({3});
  out.addFace({3, 0});
  const DistanceReport d = measureDistance(grid, out);
  EXPECT_TRUE(std::isfinite(d.hausdorff) && std::isfinite(d.mean) && std::isfinite(d.rms));
  // Vertex 3 is in no triangle; (2, 0) is sqrt(1 + 0.25) from the square.
  EXPECT_NEAR(d.output_to_input.mean * std::sqrt(2.0), (1.0 + std::sqrt(1.25)) / 3, 1e-12);
  const MeshQuality q = measureMeshQuality(out);
  EXPECT_EQ(q.triangles, 1);
  EXPECT_EQ(q.quads, 1);
  EXPECT_EQ(q.other_polygons, 2);
  EXPECT_TRUE(std::isfinite(q.quad_angle_deviation));
}

// ---- mesh quality ---------------------------------------------------------------------

TEST(MetricsMeshQuality, Cube) {
  const MeshQuality q = measureMeshQuality(cube());
  EXPECT_EQ(q.faces, 6);
  EXPECT_EQ(q.quads, 6);
  EXPECT_EQ(q.triangles, 0);
  EXPECT_EQ(q.other_polygons, 0);
  EXPECT_DOUBLE_EQ(q.quad_fraction, 1.0);
  EXPECT_EQ(q.boundary_vertices, 0);
  EXPECT_EQ(q.interior_vertices, 8);
  // Closed mesh: every corner is interior with valence 3, hence irregular.
  EXPECT_EQ(q.irregular_interior_vertices, 8);
  EXPECT_NEAR(q.quad_angle_deviation, 0.0, 1e-12);
  EXPECT_NEAR(q.quad_angle_min, 90.0, 1e-12);
  EXPECT_NEAR(q.quad_angle_max, 90.0, 1e-12);
  // The cube against its own triangulation: zero distance.
  const PolygonMesh c = cube();
  const DistanceReport d = measureDistance(triangulate(c), c);
  EXPECT_LT(d.hausdorff, 1e-12);
}

TEST(MetricsMeshQuality, GridAndMixedFaces) {
  PolygonMesh grid = quadGrid(4, 0.0);
  MeshQuality q = measureMeshQuality(grid);
  EXPECT_EQ(q.quads, 16);
  EXPECT_EQ(q.boundary_vertices, 16);
  EXPECT_EQ(q.interior_vertices, 9);
  EXPECT_EQ(q.irregular_interior_vertices, 0);
  // A triangle and a pentagon: counts, fractions and their corner angles.
  PolygonMesh mixed;
  mixed.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0),   Vec3(0, 1, 0),  Vec3(2, 0, 0),
                     Vec3(3, 1, 0), Vec3(2.5, 2, 0), Vec3(1.5, 2, 0)};
  mixed.addFace({0, 1, 2});
  mixed.addFace({1, 3, 4, 5, 6});
  q = measureMeshQuality(mixed);
  EXPECT_EQ(q.triangles, 1);
  EXPECT_EQ(q.other_polygons, 1);
  EXPECT_EQ(q.quad_fraction, 0.0);
  EXPECT_NEAR(q.corner_angle_min, 45.0, 1e-12);
  EXPECT_EQ(q.quad_angle_deviation, 0.0);
  PolygonMesh bad = grid;
  bad.indices[0] = -1;
  EXPECT_THROW(measureMeshQuality(bad), InvalidInputError);
}

TEST(MetricsMeshQuality, TorusGridIsRegular) {
  const MeshQuality q = measureMeshQuality(torusQuads(1.0, 0.3, 48, 16));
  EXPECT_EQ(q.quads, 48 * 16);
  EXPECT_DOUBLE_EQ(q.quad_fraction, 1.0);
  EXPECT_EQ(q.boundary_vertices, 0);
  EXPECT_EQ(q.irregular_interior_vertices, 0);
  // Parameter lines of the torus are orthogonal; the chord quads are isosceles
  // trapezoids, off by half the parallel's turning angle (~a few degrees).
  EXPECT_LT(q.quad_angle_deviation, 5.0);
}

// ---- alignment --------------------------------------------------------------------------

TEST(MetricsAlignment, TorusGridFollowsPrincipalDirections) {
  const double R = 1.0, r = 0.3;
  const int nu = 120, nv = 40;
  const TriangleMesh torus = shapes::torus(R, r, nu, nv);
  std::vector<Vec3> d1;
  std::vector<double> k1, k2;
  torusCurvature(R, r, nu, nv, d1, k1, k2);
  const PolygonMesh quads = torusQuads(R, r, 48, 16);  // a coarser grid, not a vertex subset
  const QualityReport report = measureQuality(torus, quads, d1, k1, k2);
  ASSERT_TRUE(report.has_alignment);
  EXPECT_EQ(report.alignment.edges_total, 2 * 48 * 16);
  EXPECT_EQ(report.alignment.edges_measured, report.alignment.edges_total);
  EXPECT_LT(report.alignment.mean_deg, 1.0);
  EXPECT_LT(report.alignment.max_deg, 3.0);
  EXPECT_EQ(report.mesh.irregular_interior_vertices, 0);
  EXPECT_GT(report.distance.hausdorff, 0);
  // A tree kept across calls gives the same figures.
  const AabbTree tree(torus);
  const QualityReport again = measureQuality(torus, tree, quads, d1, k1, k2);
  EXPECT_EQ(again.distance.hausdorff, report.distance.hausdorff);
  EXPECT_EQ(again.alignment.mean_deg, report.alignment.mean_deg);
  EXPECT_FALSE(measureQuality(torus, tree, quads).has_alignment);
  Statistics stats;
  fillStatistics(report, stats);
  EXPECT_EQ(stats.error.hausdorff, report.distance.hausdorff);
  EXPECT_EQ(stats.error.mean, report.distance.mean);
  EXPECT_EQ(stats.error.rms, report.distance.rms);
  EXPECT_EQ(stats.quality.quad_fraction, report.mesh.quad_fraction);
  EXPECT_EQ(stats.quality.irregular_vertices, report.mesh.irregular_interior_vertices);
  EXPECT_EQ(stats.quality.alignment_deg, report.alignment.mean_deg);
  EXPECT_EQ(stats.quality.alignment_edges, report.alignment.edges_measured);
}

TEST(MetricsAlignment, DiagonalGridOnCylinderIs45Degrees) {
  const double rad = 1.0;
  const int nu = 128, nv = 40;
  const TriangleMesh cyl = shapes::cylinder(rad, 2.0, nu, nv);
  std::vector<Vec3> d1;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double u = 2 * kPi * i / nu;
      d1.emplace_back(-std::sin(u), std::cos(u), 0.0);  // around: k1 = 1 / rad
    }
  const std::vector<double> k1(d1.size(), 1 / rad), k2(d1.size(), 0.0);
  const int N = 24;
  const int rows = static_cast<int>(2.0 / (kPi * rad / N));
  const PolygonMesh diamonds = cylinderDiamonds(rad, N, rows);
  ASSERT_GT(diamonds.numFaces(), 0);
  const AabbTree tree(cyl);
  const AlignmentReport a = measureAlignment(cyl, tree, diamonds, d1, k1, k2);
  EXPECT_EQ(a.edges_measured, a.edges_total);
  // Chords of the helices tilt slightly toward the axis: just under 45°.
  EXPECT_GT(a.mean_deg, 44.0);
  EXPECT_LE(a.mean_deg, 45.0 + 1e-9);
  const MeshQuality q = measureMeshQuality(diamonds);
  EXPECT_EQ(q.irregular_interior_vertices, 0);
}

TEST(MetricsAlignment, IsotropicRegionsAreSkipped) {
  const TriangleMesh sphere = shapes::icosphere(3);
  std::vector<Vec3> d1;
  for (const Vec3& p : sphere.positions) d1.push_back(p.unitOrthogonal());
  const std::vector<double> k(sphere.positions.size(), 1.0);
  const AabbTree tree(sphere);
  const AlignmentReport a = measureAlignment(sphere, tree, toPolygonMesh(sphere), d1, k, k);
  EXPECT_GT(a.edges_total, 0);
  EXPECT_EQ(a.edges_measured, 0);
  EXPECT_EQ(a.mean_deg, 0.0);
  EXPECT_THROW(
      measureAlignment(sphere, tree, toPolygonMesh(sphere), d1, k, std::vector<double>(3, 0.0)),
      InvalidInputError);
}

// ---- real models ---------------------------------------------------------------------------

TEST(MetricsModels, BunnyAgainstItsSubdivision) {
  AQ_REQUIRE_SHARED_MODEL(path, "stanford-bunny.obj");
  const TriangleMesh bunny = clean(readMeshFile(path));
  // Midpoint subdivision keeps the surface: zero distance both ways.
  const DistanceReport same = measureDistance(bunny, toPolygonMesh(shapes::subdivide(bunny)));
  EXPECT_LT(same.hausdorff, 1e-9);
  // A 1% offset along the bounding-box diagonal direction: ~1% of the diagonal.
  TriangleMesh moved = bunny;
  const BoundingBox box = boundingBox(bunny.positions);
  const Vec3 shift = 0.01 * (box.max - box.min);
  for (Vec3& p : moved.positions) p += shift;
  const DistanceReport d = measureDistance(bunny, toPolygonMesh(moved));
  EXPECT_GT(d.hausdorff, 0.002);
  EXPECT_LE(d.hausdorff, 0.01 + 1e-9);  // a point moves exactly 0.01 diagonal
  EXPECT_GT(d.mean, 0.0005);
}

}  // namespace
}  // namespace aq
