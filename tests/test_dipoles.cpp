// Cancelling singularity pairs closer than the field's scale (dipoles.h),
// through computeCrossField's dipole_distance, on analytic fields: a flat
// square whose targets turn about given points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cross_field.h"
#include "curvature.h"
#include "dipoles.h"
#include "shapes.h"
#include "topology.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Angle between two crosses (mod 90°) in the plane of n, in degrees.
double crossAngleDeg(const Vec3& a, const Vec3& b, const Vec3& n) {
  const double t = std::atan2(n.dot(a.cross(b)), a.dot(b));
  return std::abs(std::remainder(t, kPi / 2)) * 180.0 / kPi;
}

// A flat square whose anisotropy turns a quarter turn about each point
// (counter-clockwise for +1, clockwise for −1): d1's angle is
// Σ sign arg(x − p) / 4.
struct Turn {
  Vec3 point;
  int sign;
};
PrincipalCurvature turningCurvature(const TriangleMesh& mesh, const std::vector<Turn>& turns) {
  PrincipalCurvature c;
  for (const Vec3& x : mesh.positions) {
    double angle = 0;
    for (const Turn& t : turns)
      angle += t.sign * std::atan2(x.y() - t.point.y(), x.x() - t.point.x()) / 4;
    c.normals.push_back(Vec3::UnitZ());
    c.d1.emplace_back(std::cos(angle), std::sin(angle), 0.0);
    c.d2.push_back(Vec3::UnitZ().cross(c.d1.back()));
    c.k1.push_back(10.0);
    c.k2.push_back(0.0);
  }
  return c;
}

CrossFieldOptions fieldOptions(double scale, double dipole_distance) {
  CrossFieldOptions options;
  options.scale = scale;
  options.dipole_distance = dipole_distance;
  return options;
}

// The largest angle between neighbouring crosses of a flat mesh (degrees).
double largestTurnDeg(const TriangleMesh& mesh, const CrossField& field) {
  double turn = 0;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      turn = std::max(turn, crossAngleDeg(field.directions[t[k]], field.directions[t[(k + 1) % 3]],
                                          Vec3::UnitZ()));
  return turn;
}

TEST(Dipoles, OppositeSingularitiesCloserThanTheScaleCancel) {
  const TriangleMesh mesh = shapes::grid(60);
  const Topology topo(mesh);
  // Targets averaged over 0.02 keep a pair 0.1 apart (over 0.04 they cancel
  // already); pairs within 0.12 are cancelled.
  const CrossFieldOptions options = fieldOptions(0.02, 6.0), keep_all = fieldOptions(0.02, 0.0);
  struct Case {
    double separation;
    size_t kept;  // singularities left by default
  };
  for (const Case& c : {Case{0.1, 0}, Case{0.3, 2}}) {
    const Vec3 p(0.5 - c.separation / 2, 0.5, 0), q(0.5 + c.separation / 2, 0.5, 0);
    const PrincipalCurvature curvature = turningCurvature(mesh, {{p, 1}, {q, -1}});
    const CrossField followed = computeCrossField(mesh, topo, curvature, keep_all);
    ASSERT_EQ(followed.singularities.size(), 2u) << c.separation;
    const CrossField field = computeCrossField(mesh, topo, curvature, options);
    EXPECT_EQ(field.singularities.size(), c.kept) << c.separation;
    EXPECT_EQ(singularityIndexSumQuarters(field), 0);
    // Smooth where a pair was: neighbouring crosses within a few degrees.
    const double turn = largestTurnDeg(mesh, field);
    if (c.kept == 0) {
      EXPECT_LT(turn, 10.0);
    }
    // Away from the pair the field is the one that follows the targets.
    for (int v = 0; v < mesh.numVertices(); ++v) {
      const Vec3& x = mesh.positions[v];
      if ((x - p).norm() > 0.3 && (x - q).norm() > 0.3) {
        EXPECT_LT(crossAngleDeg(field.directions[v], followed.directions[v], Vec3::UnitZ()), 1e-9);
      }
    }
  }
}

TEST(Dipoles, ASingularityThatCloseToAFreeBoundaryLeaves) {
  const TriangleMesh mesh = shapes::grid(60);
  const Topology topo(mesh);
  // Within 0.12 of the boundary a singularity leaves.
  const CrossFieldOptions options = fieldOptions(0.02, 6.0), keep_all = fieldOptions(0.02, 0.0);
  for (const double height : {0.05, 0.5}) {
    const PrincipalCurvature curvature = turningCurvature(mesh, {{Vec3(0.51, height, 0), 1}});
    ASSERT_EQ(computeCrossField(mesh, topo, curvature, keep_all).singularities.size(), 1u);
    const CrossField field = computeCrossField(mesh, topo, curvature, options);
    if (height < 0.1) {
      EXPECT_TRUE(field.singularities.empty());
      // It left through the boundary three edges away: the field turns there
      // by up to 12° per edge, a singular face by 45°.
      EXPECT_LT(largestTurnDeg(mesh, field), 15.0);
    } else {
      ASSERT_EQ(field.singularities.size(), 1u);
      EXPECT_EQ(field.singularities[0].index_quarters, 1);
    }
  }
}

TEST(Dipoles, APairCancelsWhereTheMeshIsCoarseAgainstTheScale) {
  // A pair two edges apart on a grid of 1/12, cancelled within 0.2: the
  // vertices whose distances to the two add up to their separation plus 0.2
  // are a handful, and hardly one of them has all its neighbours among them
  // (the re-solved region grows by rings). The pair is the field's own (a
  // geometric feature the averaging keeps), so cancelDipoles runs directly
  // on the flat grid: unit weights, no transport, the x axis as the basis.
  const TriangleMesh mesh = shapes::grid(12);
  const Topology topo(mesh);
  const Vec3 p(5.0 / 12 + 0.01, 0.5 + 0.01, 0), q(7.0 / 12 + 0.01, 0.5 + 0.01, 0);
  const PrincipalCurvature curvature = turningCurvature(mesh, {{p, 1}, {q, -1}});
  CrossField field;
  field.normals = curvature.normals;
  field.directions = curvature.d1;
  computeMatchingsAndSingularities(mesh, topo, &field);
  ASSERT_EQ(field.singularities.size(), 2u);
  FieldEnergy energy;
  energy.weight.assign(topo.numEdges(), 1.0);
  energy.transport_angle.assign(topo.numEdges(), 0.0);
  energy.fixed.assign(mesh.numVertices(), 0);
  const std::vector<Vec3> basis(mesh.numVertices(), Vec3::UnitX());
  cancelDipoles(mesh, topo, energy, basis, 0.2, &field);
  EXPECT_TRUE(field.singularities.empty());
  EXPECT_LT(largestTurnDeg(mesh, field), 30.0);
}

TEST(Dipoles, TheLocalUpdateMatchesAFullPass) {
  const TriangleMesh mesh = shapes::grid(30);
  const Topology topo(mesh);
  CrossField field = computeCrossField(
      mesh, topo, turningCurvature(mesh, {{Vec3(0.3, 0.5, 0), 1}, {Vec3(0.7, 0.5, 0), -1}}),
      fieldOptions(0.05, 0.0));
  // Turn a patch of crosses by 30°, 60°, ... and measure only there.
  std::vector<int> changed;
  for (int v = 0; v < mesh.numVertices(); ++v)
    if ((mesh.positions[v] - Vec3(0.5, 0.5, 0)).norm() < 0.2) {
      const double angle = kPi / 6 * (v % 5);
      const Vec3& d = field.directions[v];
      field.directions[v] = std::cos(angle) * d + std::sin(angle) * Vec3::UnitZ().cross(d);
      changed.push_back(v);
    }
  CrossField full = field;
  computeMatchingsAndSingularities(mesh, topo, &full);
  updateMatchingsAndSingularities(mesh, topo, changed, &field);
  EXPECT_FALSE(full.singularities.empty());
  EXPECT_EQ(field.matching, full.matching);
  ASSERT_EQ(field.singularities.size(), full.singularities.size());
  for (size_t i = 0; i < full.singularities.size(); ++i) {
    EXPECT_EQ(field.singularities[i].face, full.singularities[i].face);
    EXPECT_EQ(field.singularities[i].index_quarters, full.singularities[i].index_quarters);
  }
}

}  // namespace
}  // namespace aq
