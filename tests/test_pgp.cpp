#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "errors.h"
#include "pgp.h"
#include "pgp_test_util.h"
#include "shapes.h"

namespace aq {
namespace {

TEST(PgpFrameTransform, ComposeInverseAndIsoLines) {
  for (int r = 0; r < 4; ++r) {
    FrameTransform t;
    t.r = r;
    t.k = {2, -3};
    EXPECT_TRUE(t.compose(t.inverse()).isIdentity());
    EXPECT_TRUE(t.inverse().compose(t).isIdentity());
    const Vec2 x(0.3, 0.7);
    EXPECT_NEAR((t.inverse().apply(t.apply(x)) - x).norm(), 0.0, 1e-12);
    // An iso-line of component c at level L maps onto an iso-line of the target chart.
    for (int c = 0; c < 2; ++c) {
      int c2;
      long l2;
      t.mapIsoLine(c, 5, &c2, &l2);
      Vec2 p(0.1, 0.2);
      p[c] = 5;
      EXPECT_NEAR(t.apply(p)[c2], static_cast<double>(l2), 1e-12);
      p[1 - c] = 0.9;
      EXPECT_NEAR(t.apply(p)[c2], static_cast<double>(l2), 1e-12);
    }
  }
  FrameTransform q;
  q.r = 1;
  EXPECT_EQ(q.compose(q).compose(q).compose(q).r, 0);
}

TEST(Pgp, RejectsBadInput) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 20, 8);
  const Topology topo(m);
  CrossField f = test::torusField(m, topo);
  PgpOptions o;
  o.spacing = 0;
  EXPECT_THROW(computeParameterization(m, topo, f, o), InvalidInputError);
  f.directions.pop_back();
  o.spacing = 0.1;
  EXPECT_THROW(computeParameterization(m, topo, f, o), InvalidInputError);
}

// On a torus with the parallel field the phases follow the field: θ winds
// along the parallels, φ along the meridians with period = spacing, and no
// face is singular.
TEST(Pgp, TorusFollowsFieldWithoutSingularities) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 120, 36);
  const Topology topo(m);
  const CrossField f = test::torusField(m, topo);
  ASSERT_TRUE(f.singularities.empty());
  PgpOptions o;
  o.spacing = 2 * M_PI * 0.3 / 8;  // 8 periods around the tube
  const Parameterization p = computeParameterization(m, topo, f, o);
  EXPECT_EQ(p.numSingularFaces(), 0);
  double align_sum = 0, mag_sum = 0;
  for (int t = 0; t < m.numFaces(); ++t) {
    const auto x = p.faceCoords(topo, t);
    const Vec3 a = m.positions[m.triangles[t][0]], b = m.positions[m.triangles[t][1]],
               c = m.positions[m.triangles[t][2]];
    const Vec3 n = (b - a).cross(c - a).normalized();
    // Gradient of the linear φ on the face.
    Vec3 g = Vec3::Zero();
    const double area2 = (b - a).cross(c - a).norm();
    const std::array<Vec3, 3> pts{a, b, c};
    for (int k = 0; k < 3; ++k) g += x[k][1] * n.cross(pts[(k + 2) % 3] - pts[(k + 1) % 3]) / area2;
    const Vec3 centroid = (a + b + c) / 3;
    const Vec3 d = Vec3(-centroid.y(), centroid.x(), 0).normalized();
    const Vec3 expect = n.cross(d).normalized();
    align_sum += std::abs(g.normalized().dot(expect));
    mag_sum += g.norm() * o.spacing;
  }
  EXPECT_GT(align_sum / m.numFaces(), 0.98);
  EXPECT_NEAR(mag_sum / m.numFaces(), 1.0, 0.05);
}

TEST(Pgp, SphereSingularitiesAreFew) {
  const TriangleMesh m = shapes::icosphere(4);
  const Topology topo(m);
  const CrossField f = test::cubeField(m, topo);
  PgpOptions o;
  o.spacing = 0.25;
  const Parameterization p = computeParameterization(m, topo, f, o);
  EXPECT_GE(p.numSingularFaces(), 8);
  EXPECT_LE(p.numSingularFaces(), 40);
}

bool sameBits(const Parameterization& a, const Parameterization& b) {
  if (a.coords.size() != b.coords.size() || a.transform.size() != b.transform.size() ||
      a.singular != b.singular)
    return false;
  if (std::memcmp(a.coords.data(), b.coords.data(), a.coords.size() * sizeof(Vec2)) != 0)
    return false;
  for (size_t h = 0; h < a.transform.size(); ++h)
    if (a.transform[h].r != b.transform[h].r || a.transform[h].k != b.transform[h].k) return false;
  return true;
}

// The multigrid's compact finest-level blocks (rotations after a signed
// gather) must reproduce the general 4×4 blocks bit for bit, for every
// matching: the cube field on a sphere, each vertex's branch turned by
// v mod 4 quarter turns (the same crosses), has all four.
TEST(Pgp, CompactBlocksGiveTheGeneralBlocksBits) {
  const TriangleMesh m = shapes::icosphere(4);
  const Topology topo(m);
  CrossField f = test::cubeField(m, topo);
  for (int v = 0; v < m.numVertices(); ++v)
    for (int q = 0; q < v % 4; ++q) f.directions[v] = f.normals[v].cross(f.directions[v]);
  computeMatchingsAndSingularities(m, topo, &f);
  std::array<int, 4> seen{};
  for (int r : f.matching) ++seen[r % 4];
  for (int r = 0; r < 4; ++r) EXPECT_GT(seen[r], 0) << "matching " << r;
  PgpOptions o;
  o.spacing = 0.1;
  o.multigrid_min_vertices = 500;  // the multigrid path on a small mesh
  const Parameterization compact = computeParameterization(m, topo, f, o);
  o.compact_blocks = false;
  const Parameterization general = computeParameterization(m, topo, f, o);
  EXPECT_TRUE(sameBits(compact, general));
  EXPECT_GE(compact.numSingularFaces(), 8);
}

// A star index built ahead (as the pipeline does during the cross field)
// gives the same parameterization; one of another topology is refused.
TEST(Pgp, StarIndexBuiltAheadGivesTheSameResult) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 120, 36);
  const Topology topo(m);
  const CrossField f = test::torusField(m, topo);
  PgpOptions o;
  o.spacing = 2 * M_PI * 0.3 / 8;
  o.multigrid_min_vertices = 500;
  const Parameterization own = computeParameterization(m, topo, f, o);
  const StarIndex index(topo);
  o.star_index = &index;
  const Parameterization ahead = computeParameterization(m, topo, f, o);
  EXPECT_TRUE(sameBits(own, ahead));
  EXPECT_EQ(ahead.numSingularFaces(), 0);
  const TriangleMesh other = shapes::torus(1.0, 0.3, 60, 18);
  const Topology other_topology(other);
  const StarIndex wrong(other_topology);
  o.star_index = &wrong;
  EXPECT_THROW(computeParameterization(m, topo, f, o), InvalidInputError);
  EXPECT_THROW(computeCurlScales(m, topo, f, o), InvalidInputError);
}

TEST(Pgp, RefinementResolvesThePeriod) {
  const TriangleMesh m = shapes::torus(1.0, 0.3, 24, 8);
  const Topology topo(m);
  const CrossField f = test::torusField(m, topo);
  const RefinedMesh r = refineForSpacing(m, topo, f, 0.05);
  EXPECT_GE(r.levels, 1);
  const Topology rt(r.mesh);
  EXPECT_LE(meanEdgeLength(r.mesh, rt), 0.05 / 3 + 1e-12);
  EXPECT_EQ(r.field.directions.size(), r.mesh.positions.size());
  EXPECT_TRUE(r.field.singularities.empty());
}

}  // namespace
}  // namespace aq
