#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "clean.h"
#include "cross_field.h"
#include "curvature.h"
#include "errors.h"
#include "io.h"
#include "pipeline.h"
#include "shapes.h"
#include "test_util.h"
#include "topology.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Torus (R, r) field along the parallels, with analytic normals.
CrossField torusParallelField(const TriangleMesh& mesh) {
  CrossField field;
  for (const Vec3& p : mesh.positions) {
    const double u = std::atan2(p.y(), p.x());
    const Vec3 c(2.0 * std::cos(u), 2.0 * std::sin(u), 0.0);
    field.normals.push_back((p - c).normalized());
    field.directions.push_back(Vec3(-std::sin(u), std::cos(u), 0.0));
  }
  return field;
}

TEST(CrossFieldMatching, TorusParallelsHaveNoSingularities) {
  const TriangleMesh mesh = shapes::torus(2.0, 0.5, 48, 16);
  const Topology topo(mesh);
  CrossField field = torusParallelField(mesh);
  computeMatchingsAndSingularities(mesh, topo, &field);
  EXPECT_TRUE(field.singularities.empty());
  EXPECT_EQ(singularityIndexSumQuarters(field), 0);
  for (int h = 0; h < topo.numHalfedges(); ++h) EXPECT_EQ(field.matching[h], 0);
}

TEST(CrossFieldMatching, TorusRotatedBranchesStillClose) {
  // Replacing directions by random branches of the same cross changes the matchings, not the
  // singularities.
  const TriangleMesh mesh = shapes::torus(2.0, 0.5, 40, 14);
  const Topology topo(mesh);
  CrossField field = torusParallelField(mesh);
  std::mt19937 rng(7);
  std::vector<int> branch(mesh.numVertices());
  for (int v = 0; v < mesh.numVertices(); ++v) {
    branch[v] = static_cast<int>(rng() % 4);
    for (int b = 0; b < branch[v]; ++b)
      field.directions[v] = field.normals[v].cross(field.directions[v]);
  }
  computeMatchingsAndSingularities(mesh, topo, &field);
  EXPECT_TRUE(field.singularities.empty());
  for (int h = 0; h < topo.numHalfedges(); ++h) {
    const int i = topo.from(h), j = topo.to(h);
    // rotating d_j by r quarter turns undoes j's branch and applies i's.
    EXPECT_EQ(field.matching[h], ((branch[i] - branch[j]) % 4 + 4) % 4) << h;
    if (topo.twin(h) >= 0) {
      EXPECT_EQ(field.matching[topo.twin(h)], (4 - field.matching[h]) % 4);
    }
  }
}

TEST(CrossFieldMatching, IcosphereIndexSumIsTwo) {
  const TriangleMesh mesh = shapes::icosphere(3);
  const Topology topo(mesh);
  // Field along the meridians (projection of z): one singularity of index +1 at each pole
  // (four quarters), or split into quarters by the coarse sampling.
  CrossField field;
  for (const Vec3& p : mesh.positions) {
    const Vec3 n = p.normalized();
    Vec3 d = Vec3::UnitZ() - n * n.z();
    if (d.norm() < 1e-9) d = n.unitOrthogonal();
    field.normals.push_back(n);
    field.directions.push_back(d.normalized());
  }
  computeMatchingsAndSingularities(mesh, topo, &field);
  EXPECT_EQ(singularityIndexSumQuarters(field), 8);
  for (const FieldSingularity& s : field.singularities) {
    const auto& t = mesh.triangles[s.face];
    const double z = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]).z() / 3;
    EXPECT_GT(std::abs(z), 0.9) << "singularity away from the poles";
  }

  // Any field, even random, satisfies Poincaré–Hopf.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(0.0, 2 * kPi);
  for (int v = 0; v < mesh.numVertices(); ++v) {
    const Vec3 a = field.normals[v].unitOrthogonal(), b = field.normals[v].cross(a);
    const double t = angle(rng);
    field.directions[v] = std::cos(t) * a + std::sin(t) * b;
  }
  computeMatchingsAndSingularities(mesh, topo, &field);
  EXPECT_EQ(singularityIndexSumQuarters(field), 8);
  EXPECT_GT(field.singularities.size(), 10u);
}

TEST(CrossFieldMatching, TransportIsInvertible) {
  const Vec3 a = Vec3(1, 2, 3).normalized(), b = Vec3(-1, 0.5, 2).normalized();
  const Vec3 v = a.unitOrthogonal();
  const Vec3 t = transportVector(v, a, b);
  EXPECT_NEAR(t.dot(b), 0.0, 1e-12);
  EXPECT_NEAR(t.norm(), 1.0, 1e-12);
  EXPECT_NEAR((transportVector(t, b, a) - v).norm(), 0.0, 1e-12);
  const Vec3 o = transportVector(v, a, -a);
  EXPECT_NEAR(o.dot(a), 0.0, 1e-12);
  EXPECT_NEAR(o.norm(), 1.0, 1e-12);
}

TEST(CrossFieldMatching, RejectsWrongSizes) {
  const TriangleMesh mesh = shapes::icosphere(1);
  const Topology topo(mesh);
  CrossField field;
  EXPECT_THROW(computeMatchingsAndSingularities(mesh, topo, &field), InvalidInputError);
}

}  // namespace
}  // namespace aq

namespace aq {
TriangleMesh irregularTorus(double R, double r, int nu, int nv, double jitter, unsigned seed);
namespace {

double crossAngleDeg(const Vec3& a, const Vec3& b, const Vec3& n) {
  // Angle between two crosses (mod 90°) in the plane of n.
  const double t = std::atan2(n.dot(a.cross(b)), a.dot(b));
  double r = std::remainder(t, kPi / 2);
  return std::abs(r) * 180.0 / kPi;
}

CrossField fieldOf(const TriangleMesh& mesh, const Topology& topo, CrossFieldOptions o = {}) {
  return computeCrossField(mesh, topo, computeCurvature(mesh, topo), o);
}

double torusFieldError(const TriangleMesh& mesh, const CrossField& field) {
  double err = 0;
  for (int v = 0; v < mesh.numVertices(); ++v) {
    const Vec3& p = mesh.positions[v];
    const double u = std::atan2(p.y(), p.x());
    err +=
        crossAngleDeg(field.directions[v], Vec3(-std::sin(u), std::cos(u), 0.0), field.normals[v]);
  }
  return err / mesh.numVertices();
}

TriangleMesh noisySphere(int level, double amplitude, unsigned seed) {
  TriangleMesh mesh = shapes::icosphere(level);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Vec3& p : mesh.positions) p *= 1.0 + amplitude * u(rng);
  return mesh;
}

Vec3 faceCenter(const TriangleMesh& mesh, int f) {
  const auto& t = mesh.triangles[f];
  return (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0;
}

TEST(CrossField, TorusFollowsParallels) {
  for (double jitter : {0.0, 0.6}) {
    const TriangleMesh mesh =
        jitter > 0 ? irregularTorus(2.0, 0.5, 96, 32, jitter, 11) : shapes::torus(2.0, 0.5, 96, 32);
    const CrossField field = fieldOf(mesh, Topology(mesh));
    const double err = torusFieldError(mesh, field);
    std::printf("torus (jitter %.1f): mean angle to the parallels %.3f deg, %zu singularities\n",
                jitter, err, field.singularities.size());
    EXPECT_LT(err, 3.0);
    EXPECT_TRUE(field.singularities.empty());
    for (int v = 0; v < mesh.numVertices(); ++v) {
      EXPECT_NEAR(field.directions[v].norm(), 1.0, 1e-9);
      EXPECT_NEAR(field.directions[v].dot(field.normals[v]), 0.0, 1e-9);
    }
  }
}

TEST(CrossField, CylinderFollowsAxis) {
  const TriangleMesh mesh = shapes::cylinder(0.5, 2.0, 48, 30);
  const CrossField field = fieldOf(mesh, Topology(mesh));
  double err = 0;
  for (int v = 0; v < mesh.numVertices(); ++v)
    err += crossAngleDeg(field.directions[v], Vec3::UnitZ(), field.normals[v]);
  err /= mesh.numVertices();
  std::printf("cylinder: mean angle to the axis %.3f deg\n", err);
  EXPECT_LT(err, 3.0);
  EXPECT_TRUE(field.singularities.empty());
}

TEST(CrossField, EllipsoidSingularitiesNearUmbilics) {
  const double a = 1, b = 0.7, c = 0.4;
  const double ux = a * std::sqrt((a * a - b * b) / (a * a - c * c));
  const double uz = c * std::sqrt((b * b - c * c) / (a * a - c * c));
  for (int level : {4, 5}) {
    const TriangleMesh mesh = shapes::ellipsoid(a, b, c, level);
    const CrossField field = fieldOf(mesh, Topology(mesh));
    std::printf("ellipsoid level %d: %zu singularities:", level, field.singularities.size());
    EXPECT_EQ(singularityIndexSumQuarters(field), 8);  // χ = 2
    // Each umbilic (index +1/2 for the principal directions) holds +1/2 of the smooth
    // field: one or two singularities close by, nothing elsewhere.
    EXPECT_LE(field.singularities.size(), 8u);
    for (const FieldSingularity& s : field.singularities) {
      const Vec3 p = faceCenter(mesh, s.face);
      const Vec3 umbilic(p.x() > 0 ? ux : -ux, 0.0, p.z() > 0 ? uz : -uz);
      std::printf(" %+d (%.3f from an umbilic)", s.index_quarters, (p - umbilic).norm());
      EXPECT_GT(s.index_quarters, 0);
      EXPECT_LT((p - umbilic).norm(), 0.25);
    }
    std::printf("\n");
  }
}

TEST(CrossField, PoincareHopfOnClosedMeshes) {
  std::vector<std::pair<std::string, TriangleMesh>> meshes = {
      {"icosphere", shapes::icosphere(3)},
      {"icosahedron", shapes::icosphere(0)},
      {"coarse torus", shapes::torus(2.0, 0.8, 6, 4)},
      {"torus", shapes::torus(2.0, 0.5, 40, 14)},
      {"irregular torus", irregularTorus(2.0, 0.7, 30, 12, 0.8, 3)},
      {"ellipsoid", shapes::ellipsoid(1.0, 0.7, 0.4, 3)},
      {"noisy sphere", noisySphere(3, 0.05, 9)}};
  for (const auto& [name, mesh] : meshes) {
    const Topology topo(mesh);
    const int chi = checkPolygonMesh(toPolygonMesh(mesh)).euler_characteristic;
    const CrossField field = fieldOf(mesh, topo);
    EXPECT_EQ(singularityIndexSumQuarters(field), 4 * chi) << name;
  }
}

TEST(CrossField, PoincareHopfOnRealModels) {
  int found = 0;
  for (const auto& [file, chi] : std::vector<std::pair<std::string, int>>{
           {"spot.obj", 2}, {"fandisk.obj", 2}, {"rocker-arm.obj", 0}}) {
    const std::string path = test::sharedModel(file);
    if (path.empty()) continue;
    ++found;
    const TriangleMesh mesh = clean(readMeshFile(path));
    const Topology topo(mesh);
    ASSERT_EQ(checkPolygonMesh(toPolygonMesh(mesh)).euler_characteristic, chi) << file;
    const CrossField field = fieldOf(mesh, topo);
    int positive = 0;
    for (const FieldSingularity& s : field.singularities) positive += s.index_quarters > 0;
    std::printf("%s: %zu singularities (%d positive), index sum %d/4\n", file.c_str(),
                field.singularities.size(), positive, singularityIndexSumQuarters(field));
    EXPECT_EQ(singularityIndexSumQuarters(field), 4 * chi) << file;
    EXPECT_LT(field.singularities.size(), mesh.numVertices() / 25u) << file;
  }
  if (found == 0) GTEST_SKIP() << "../shared/models absent: skipping test";
}

TEST(CrossField, ScaleInvariant) {
  TriangleMesh mesh = shapes::ellipsoid(1.0, 0.7, 0.4, 3);
  const Topology topo(mesh);
  const CrossField a = fieldOf(mesh, topo);
  for (Vec3& p : mesh.positions) p *= 1000.0;
  const CrossField b = fieldOf(mesh, topo);
  double worst = 0;
  for (int v = 0; v < mesh.numVertices(); ++v)
    worst = std::max(worst, crossAngleDeg(a.directions[v], b.directions[v], a.normals[v]));
  EXPECT_LT(worst, 1e-4);
  // Matchings depend on which branch represents the cross; the singularities do not.
  ASSERT_EQ(a.singularities.size(), b.singularities.size());
  for (size_t i = 0; i < a.singularities.size(); ++i) {
    EXPECT_EQ(a.singularities[i].face, b.singularities[i].face);
    EXPECT_EQ(a.singularities[i].index_quarters, b.singularities[i].index_quarters);
  }
}

TEST(CrossField, NoisySphereStaysSmooth) {
  for (int level : {4, 5}) {
    const TriangleMesh mesh = noisySphere(level, 0.01, 1);
    const CrossField field = fieldOf(mesh, Topology(mesh));
    std::printf("noisy sphere level %d (%d vertices): %zu singularities\n", level,
                mesh.numVertices(), field.singularities.size());
    EXPECT_EQ(singularityIndexSumQuarters(field), 8);
    EXPECT_LE(field.singularities.size(), 24u);
  }
}

// A sphere fine enough that noise of a quarter to one edge folds its faces:
// the vertex normals point anywhere, and the field must still see a sphere
// (8 singularities of +1/4 when smooth). Before the noisy parts took their
// normals from the surface's vector area, the sphere with 0.02 of noise had
// 39 singularities summing to 0 at ℓ = 0.2 and 737 summing to 10 at 0.1.
TEST(CrossField, NoiseFinerThanTheEdgesMakesNoSingularities) {
  const TriangleMesh sphere = shapes::icosphere(6);  // edges about 0.019
  for (const double amplitude : {0.005, 0.01, 0.02}) {
    TriangleMesh mesh = sphere;
    std::mt19937 rng(7);
    std::normal_distribution<double> gauss(0.0, amplitude);
    for (Vec3& p : mesh.positions) p += Vec3(gauss(rng), gauss(rng), gauss(rng));
    const Topology topo(mesh);
    for (const double scale : {0.1, 0.2}) {
      CrossFieldOptions options;
      options.scale = scale;
      const CrossField field = fieldOf(mesh, topo, options);
      std::printf("sphere with noise %.3f at scale %.1f: %zu singularities\n", amplitude, scale,
                  field.singularities.size());
      EXPECT_EQ(singularityIndexSumQuarters(field), 8) << amplitude << " at " << scale;
      EXPECT_LE(field.singularities.size(), scale > 0.15 ? 12u : 48u)
          << amplitude << " at " << scale;
    }
  }
}

TEST(CrossField, FlatGridFallsBackToSmoothest) {
  // No anisotropy at all: the smoothest field, i.e. one constant cross.
  const TriangleMesh mesh = shapes::grid(12);
  const CrossField field = fieldOf(mesh, Topology(mesh));
  EXPECT_TRUE(field.singularities.empty());
  for (int v = 0; v < mesh.numVertices(); ++v) {
    EXPECT_EQ(field.alignment[v], 0.0);
    EXPECT_LT(crossAngleDeg(field.directions[v], field.directions[0], Vec3::UnitZ()), 1e-6);
  }
}

TEST(CrossField, SphereAndPlaneComponents) {
  // Two components, one of them without anisotropy; plus an isolated vertex.
  TriangleMesh mesh = shapes::icosphere(2);
  const TriangleMesh plane = shapes::grid(5);
  const int offset = mesh.numVertices();
  for (const Vec3& p : plane.positions) mesh.positions.push_back(p + Vec3(3, 0, 0));
  for (const auto& t : plane.triangles)
    mesh.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  mesh.positions.emplace_back(9, 9, 9);
  const CrossField field = fieldOf(mesh, Topology(mesh));
  EXPECT_EQ(singularityIndexSumQuarters(field), 8);
  for (int v = 0; v < mesh.numVertices(); ++v) ASSERT_TRUE(field.directions[v].allFinite());
  for (int v = offset + 1; v < offset + plane.numVertices(); ++v)
    EXPECT_LT(crossAngleDeg(field.directions[v], field.directions[offset], Vec3::UnitZ()), 1e-6);
}

TEST(CrossField, MultigridMatchesDirectSolve) {
  // Large meshes use multigrid-preconditioned CG instead of LDLT: same field.
  CrossFieldOptions iterative, direct;
  iterative.direct_solver_max_vertices = 0;
  direct.direct_solver_max_vertices = 1 << 30;
  for (const auto& mesh : {shapes::ellipsoid(1.0, 0.7, 0.4, 5), noisySphere(5, 0.01, 1),
                           irregularTorus(2.0, 0.5, 120, 40, 0.6, 4)}) {
    const Topology topo(mesh);
    const PrincipalCurvature c = computeCurvature(mesh, topo);
    const CrossField a = computeCrossField(mesh, topo, c, direct);
    const CrossField b = computeCrossField(mesh, topo, c, iterative);
    double mean = 0;
    for (int v = 0; v < mesh.numVertices(); ++v)
      mean += crossAngleDeg(a.directions[v], b.directions[v], a.normals[v]);
    mean /= mesh.numVertices();
    EXPECT_LT(mean, 1e-3);
    EXPECT_EQ(a.singularities.size(), b.singularities.size());
    EXPECT_EQ(singularityIndexSumQuarters(b), singularityIndexSumQuarters(a));
  }
  // The smoothest-field fallback through the iterative solver.
  const TriangleMesh flat = shapes::grid(100);
  const CrossField f = fieldOf(flat, Topology(flat), iterative);
  EXPECT_TRUE(f.singularities.empty());
  double worst = 0;
  for (int v = 0; v < flat.numVertices(); ++v)
    worst = std::max(worst, crossAngleDeg(f.directions[v], f.directions[0], Vec3::UnitZ()));
  EXPECT_LT(worst, 0.1);
  // ... and on a sphere (umbilic everywhere, up to single-precision noise): the eight +1/4
  // of the smoothest cross field.
  TriangleMesh sphere = shapes::icosphere(6);
  for (Vec3& p : sphere.positions) p = p.cast<float>().cast<double>();
  for (const CrossFieldOptions& o : {direct, iterative}) {
    const CrossField g = fieldOf(sphere, Topology(sphere), o);
    EXPECT_EQ(g.singularities.size(), 8u);
    EXPECT_EQ(singularityIndexSumQuarters(g), 8);
  }
}

TEST(CrossField, TinyAndDegenerateMeshes) {
  TriangleMesh single;
  single.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  single.triangles = {{0, 1, 2}};
  TriangleMesh tetra;
  tetra.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  TriangleMesh sliver = shapes::grid(3);  // a zero-area triangle inside a flat grid
  sliver.positions[5] = 0.5 * (sliver.positions[4] + sliver.positions[6]);
  for (const TriangleMesh& mesh : {single, tetra, sliver}) {
    const Topology topo(mesh);
    const PrincipalCurvature c = computeCurvature(mesh, topo);
    const CrossField field = computeCrossField(mesh, topo, c);
    for (int v = 0; v < mesh.numVertices(); ++v) {
      ASSERT_TRUE(field.directions[v].allFinite());
      EXPECT_NEAR(field.directions[v].norm(), 1.0, 1e-9);
    }
  }
  const Topology topo(tetra);
  EXPECT_EQ(
      singularityIndexSumQuarters(computeCrossField(tetra, topo, computeCurvature(tetra, topo))),
      8);
}

TEST(CrossField, RejectsForeignCurvature) {
  const TriangleMesh a = shapes::icosphere(1), b = shapes::icosphere(2);
  const Topology topo(a);
  EXPECT_THROW(computeCrossField(a, topo, computeCurvature(b, Topology(b))), InvalidInputError);
  CrossFieldOptions o;
  o.alignment_weight = -1;
  EXPECT_THROW(computeCrossField(a, topo, computeCurvature(a, topo), o), InvalidInputError);
}

}  // namespace
}  // namespace aq

namespace aq {
namespace {

TEST(CrossFieldPipeline, StagesStatisticsAndPolylines) {
  TriangleMesh torus = shapes::torus(2.0, 0.5, 48, 16);
  for (Vec3& p : torus.positions) p = 10.0 * p + Vec3(1, 2, 3);  // input units differ
  Pipeline pipeline;
  pipeline.loadSoup(torus, "torus");
  RemeshOptions options;
  options.target_vertices = 300;
  pipeline.remesh(options);
  // The field lives on the working mesh (the torus with its long edges split).
  const CrossField& field = pipeline.crossField();
  const TriangleMesh& working = pipeline.workingMesh().mesh;
  ASSERT_EQ(static_cast<int>(field.directions.size()), working.numVertices());
  EXPECT_GE(working.numFaces(), torus.numFaces());
  EXPECT_EQ(static_cast<int>(pipeline.curvature().k1.size()), torus.numVertices());
  EXPECT_EQ(pipeline.topology().numFaces(), torus.numFaces());
  const Statistics& stats = pipeline.statistics();
  EXPECT_EQ(stats.singularities, 0);
  EXPECT_TRUE(stats.singularity_indices.empty());
  EXPECT_TRUE(stats.timings_ms.count("curvature"));
  EXPECT_TRUE(stats.timings_ms.count("cross_field"));
  EXPECT_TRUE(stats.timings_ms.count("working_mesh"));
  EXPECT_EQ(stats.working_mesh_faces, working.numFaces());

  const std::vector<PolylineGroup> groups = pipeline.fieldPolylines();
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].name, "field_d1");
  EXPECT_EQ(groups[1].name, "field_d2");
  // Working mesh in input units: the normalization undone.
  TriangleMesh input_units = working;
  for (Vec3& p : input_units.positions) p = pipeline.denormalize(p);
  double mean_edge = 0;
  int edges = 0;
  const Topology wt(input_units);
  for (int e = 0; e < wt.numEdges(); ++e, ++edges) {
    const int h = wt.edgeHalfedge(e);
    mean_edge += (input_units.positions[wt.from(h)] - input_units.positions[wt.to(h)]).norm();
  }
  mean_edge /= edges;
  for (const PolylineGroup& g : groups) {
    ASSERT_EQ(static_cast<int>(g.polylines.size()), working.numVertices());
    for (size_t v = 0; v < g.polylines.size(); ++v) {
      const auto& seg = g.polylines[v];
      ASSERT_EQ(seg.size(), 2u);
      EXPECT_NEAR((seg[1] - seg[0]).norm(), 0.4 * mean_edge, 0.05 * mean_edge);
      EXPECT_LT((0.5 * (seg[0] + seg[1]) - input_units.positions[v]).norm(), 1e-9 * 10);
    }
  }
}

TEST(CrossFieldPipeline, SingularitiesReported) {
  Pipeline pipeline;
  pipeline.loadSoup(shapes::ellipsoid(1.0, 0.7, 0.4, 3), "ellipsoid");
  RemeshOptions options;
  options.target_vertices = 300;
  pipeline.remesh(options);
  const Statistics& stats = pipeline.statistics();
  EXPECT_EQ(stats.singularities, static_cast<int>(pipeline.crossField().singularities.size()));
  double sum = 0;
  for (double i : stats.singularity_indices) sum += i;
  EXPECT_DOUBLE_EQ(sum, 2.0);
}

}  // namespace
}  // namespace aq
