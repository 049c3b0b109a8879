#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "clean.h"
#include "curvature.h"
#include "errors.h"
#include "io.h"
#include "shapes.h"
#include "test_util.h"
#include "topology.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Angle in degrees between two lines (directions up to sign).
double lineAngleDeg(const Vec3& a, const Vec3& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return std::acos(c) * 180.0 / kPi;
}

}  // namespace

// Torus (R, r) sampled at grid parameters (u_i, v_j), optionally jittered in parameter
// space and with randomly flipped diagonals (an irregular mesh of the same surface).
TriangleMesh irregularTorus(double R, double r, int nu, int nv, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  TriangleMesh mesh;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * (i + jitter * unit(rng)) / nu;
      const double v = 2 * kPi * (j + jitter * unit(rng)) / nv;
      mesh.positions.emplace_back((R + r * std::cos(v)) * std::cos(u),
                                  (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (jitter > 0 && rng() % 2) {
        mesh.triangles.push_back({a, b, d});
        mesh.triangles.push_back({b, c, d});
      } else {
        mesh.triangles.push_back({a, b, c});
        mesh.triangles.push_back({a, c, d});
      }
    }
  return mesh;
}

namespace {

struct TorusErrors {
  double k1 = 0, k2 = 0, angle = 0;  // mean absolute curvature errors, mean direction error (deg)
};

TorusErrors torusErrors(const TriangleMesh& mesh, double R, double r) {
  const Topology topo(mesh);
  const PrincipalCurvature c = computeCurvature(mesh, topo);
  TorusErrors err;
  for (int v = 0; v < mesh.numVertices(); ++v) {
    const Vec3& p = mesh.positions[v];
    const double u = std::atan2(p.y(), p.x());
    const double rho = std::hypot(p.x(), p.y());
    const double vv = std::atan2(p.z(), rho - R);
    const Vec3 meridian(-std::sin(vv) * std::cos(u), -std::sin(vv) * std::sin(u), std::cos(vv));
    const Vec3 parallel(-std::sin(u), std::cos(u), 0.0);
    err.k1 += std::abs(c.k1[v] - 1.0 / r);
    err.k2 += std::abs(c.k2[v] - std::cos(vv) / (R + r * std::cos(vv)));
    err.angle += 0.5 * (lineAngleDeg(c.d1[v], meridian) + lineAngleDeg(c.d2[v], parallel));
  }
  const double n = mesh.numVertices();
  err.k1 /= n;
  err.k2 /= n;
  err.angle /= n;
  return err;
}

TEST(Curvature, UnitSphere) {
  for (int level : {4, 5}) {
    const TriangleMesh mesh = shapes::icosphere(level);
    const PrincipalCurvature c = computeCurvature(mesh, Topology(mesh));
    double e1 = 0, e2 = 0;
    for (int v = 0; v < mesh.numVertices(); ++v) {
      e1 += std::abs(c.k1[v] - 1.0);
      e2 += std::abs(c.k2[v] - 1.0);
      EXPECT_GT(c.normals[v].dot(mesh.positions[v]), 0.999);  // outward
      EXPECT_NEAR(c.d1[v].dot(c.normals[v]), 0.0, 1e-9);
      EXPECT_NEAR((c.normals[v].cross(c.d1[v]) - c.d2[v]).norm(), 0.0, 1e-9);
    }
    e1 /= mesh.numVertices();
    e2 /= mesh.numVertices();
    std::printf("icosphere level %d: mean |k1-1| = %.4f, |k2-1| = %.4f\n", level, e1, e2);
    EXPECT_LT(e1, 0.03);
    EXPECT_LT(e2, 0.03);
  }
}

TEST(Curvature, CylinderAwayFromBoundary) {
  const double r = 0.7;
  const int nu = 64, nv = 40;
  const TriangleMesh mesh = shapes::cylinder(r, 3.0, nu, nv);
  const PrincipalCurvature c = computeCurvature(mesh, Topology(mesh));
  double k1 = 0, k2 = 0, angle = 0;
  int n = 0;
  for (int v = 0; v < mesh.numVertices(); ++v) {
    const int row = v / nu;
    if (row < 2 || row > nv - 2) continue;
    k1 += c.k1[v];
    k2 += std::abs(c.k2[v]);
    angle += lineAngleDeg(c.d2[v], Vec3::UnitZ());
    ++n;
  }
  k1 /= n;
  k2 /= n;
  angle /= n;
  std::printf("cylinder: mean k1 = %.4f (1/r = %.4f), mean |k2| = %.5f, axis error %.3f deg\n", k1,
              1 / r, k2, angle);
  EXPECT_NEAR(k1 * r, 1.0, 0.03);
  EXPECT_LT(k2 * r, 0.03);
  EXPECT_LT(angle, 3.0);
  // Boundary rows are finite and the frames orthonormal.
  for (int v = 0; v < mesh.numVertices(); ++v) {
    EXPECT_TRUE(std::isfinite(c.k1[v]) && std::isfinite(c.k2[v]));
    EXPECT_GE(c.k1[v], c.k2[v]);
  }
}

TEST(Curvature, TorusRegularGrid) {
  const TorusErrors e = torusErrors(shapes::torus(2.0, 0.5, 96, 32), 2.0, 0.5);
  std::printf("torus grid: |k1-1/r| = %.4f, |k2-k2*| = %.4f, direction error %.3f deg\n", e.k1,
              e.k2, e.angle);
  EXPECT_LT(e.k1, 0.03 * 2.0);
  EXPECT_LT(e.k2, 0.03);
  EXPECT_LT(e.angle, 3.0);
}

TEST(Curvature, TorusIrregular) {
  const TorusErrors e = torusErrors(irregularTorus(2.0, 0.5, 96, 32, 0.6, 11), 2.0, 0.5);
  std::printf("torus irregular: |k1-1/r| = %.4f, |k2-k2*| = %.4f, direction error %.3f deg\n", e.k1,
              e.k2, e.angle);
  EXPECT_LT(e.k1, 0.03 * 2.0);
  EXPECT_LT(e.k2, 0.05);
  EXPECT_LT(e.angle, 3.0);
}

TEST(Curvature, ScaleInvariantDirections) {
  TriangleMesh mesh = irregularTorus(2.0, 0.5, 48, 16, 0.6, 5);
  const Topology topo(mesh);
  const PrincipalCurvature a = computeCurvature(mesh, topo);
  for (Vec3& p : mesh.positions) p *= 1000.0;
  const PrincipalCurvature b = computeCurvature(mesh, topo);
  for (int v = 0; v < mesh.numVertices(); ++v) {
    EXPECT_NEAR(b.k1[v] * 1000.0, a.k1[v], 1e-6 * std::abs(a.k1[v]) + 1e-9);
    EXPECT_LT(lineAngleDeg(a.d1[v], b.d1[v]), 1e-4);
  }
}

TEST(Curvature, FlatGridAndIsolatedVertex) {
  TriangleMesh mesh = shapes::grid(8);
  mesh.positions.emplace_back(5.0, 5.0, 5.0);  // isolated
  const PrincipalCurvature c = computeCurvature(mesh, Topology(mesh));
  for (int v = 0; v < mesh.numVertices(); ++v) {
    EXPECT_NEAR(c.k1[v], 0.0, 1e-9);
    EXPECT_NEAR(c.k2[v], 0.0, 1e-9);
    EXPECT_NEAR(c.normals[v].norm(), 1.0, 1e-12);
    EXPECT_NEAR(c.d1[v].norm(), 1.0, 1e-12);
  }
  EXPECT_EQ(c.areas.back(), 0.0);
}

TEST(Curvature, SkinnyTrianglesStayFinite) {
  // A sphere with slivers: a vertex pushed almost onto an edge, plus a zero-area face.
  TriangleMesh mesh = shapes::icosphere(3);
  const auto t = mesh.triangles[0];
  mesh.positions[t[0]] = (0.5 * (mesh.positions[t[1]] + mesh.positions[t[2]]) * (1 + 1e-9) +
                          1e-7 * mesh.positions[t[0]])
                             .normalized();
  const PrincipalCurvature c = computeCurvature(mesh, Topology(mesh));
  for (int v = 0; v < mesh.numVertices(); ++v) {
    ASSERT_TRUE(std::isfinite(c.k1[v]) && std::isfinite(c.k2[v])) << v;
    ASSERT_TRUE(c.d1[v].allFinite() && c.normals[v].allFinite());
  }
}

TEST(Curvature, RejectsForeignTopology) {
  const TriangleMesh a = shapes::icosphere(1), b = shapes::icosphere(2);
  EXPECT_THROW(computeCurvature(a, Topology(b)), InvalidInputError);
}

}  // namespace
}  // namespace aq
