#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cross_field.h"
#include "errors.h"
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
