// triangulate(): every polygon into faceSize − 2 triangles that stay inside it.
#include <gtest/gtest.h>

#include <cmath>

#include "mesh.h"

namespace {

// A polygon mesh of one face through `corners`, laid into the plane spanned
// by (1, 0, 1) / √2 and (0, 1, 0), so that the triangulation must work in the
// polygon's own plane rather than in the xy plane.
aq::PolygonMesh tiltedPolygon(const std::vector<aq::Vec2>& corners) {
  const aq::Vec3 u = aq::Vec3(1, 0, 1).normalized(), w(0, 1, 0);
  aq::PolygonMesh mesh;
  std::vector<int> face;
  for (const aq::Vec2& c : corners) {
    face.push_back(mesh.numVertices());
    mesh.positions.push_back(c.x() * u + c.y() * w);
  }
  mesh.addFace(face);
  return mesh;
}

// The triangles' areas, each signed by whether it faces the polygon's way.
double signedArea(const aq::TriangleMesh& tris, const aq::Vec3& normal, double* unsigned_area) {
  double sum = 0;
  *unsigned_area = 0;
  for (const auto& t : tris.triangles) {
    const aq::Vec3 n = (tris.positions[t[1]] - tris.positions[t[0]])
                           .cross(tris.positions[t[2]] - tris.positions[t[0]]);
    sum += 0.5 * (n.dot(normal) > 0 ? n.norm() : -n.norm());
    *unsigned_area += 0.5 * n.norm();
  }
  return sum;
}

const aq::Vec3 kTiltedNormal = aq::Vec3(1, 0, 1).normalized().cross(aq::Vec3(0, 1, 0));

}  // namespace

TEST(Triangulate, AConvexQuadIsSplitAlongItsShorterDiagonal) {
  const aq::PolygonMesh quad = tiltedPolygon({{0, 0}, {3, 0}, {3.2, 1}, {0, 1}});
  const aq::TriangleMesh tris = aq::triangulate(quad);
  ASSERT_EQ(tris.triangles.size(), 2u);
  // The diagonal 1–3 (length √10) is shorter than 0–2 (√11.24): both triangles hold corners 1
  // and 3.
  for (const auto& t : tris.triangles) {
    EXPECT_NE(std::find(t.begin(), t.end(), 1), t.end());
    EXPECT_NE(std::find(t.begin(), t.end(), 3), t.end());
  }
}

TEST(Triangulate, ANonConvexQuadIsSplitThroughItsReflexCorner) {
  // An arrowhead: corner 3 is reflex, and the shorter diagonal 0–2 (length 2
  // against 4) runs outside the quad; its fan would fold a triangle over.
  const aq::PolygonMesh dart = tiltedPolygon({{0, 0}, {5, 1}, {0, 2}, {1, 1}});
  const aq::TriangleMesh tris = aq::triangulate(dart);
  ASSERT_EQ(tris.triangles.size(), 2u);
  double unsigned_area = 0;
  EXPECT_NEAR(signedArea(tris, kTiltedNormal, &unsigned_area), 4.0, 1e-12);
  EXPECT_NEAR(unsigned_area, 4.0, 1e-12);  // no triangle outside the quad
}

TEST(Triangulate, ANonConvexPolygonIsClippedIntoEarsInsideIt) {
  // An L of area 3 whose fan from its first corner would leave it at the notch.
  const aq::PolygonMesh ell = tiltedPolygon({{2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}, {0, 0}});
  const aq::TriangleMesh tris = aq::triangulate(ell);
  ASSERT_EQ(tris.triangles.size(), 4u);
  double unsigned_area = 0;
  EXPECT_NEAR(signedArea(tris, kTiltedNormal, &unsigned_area), 3.0, 1e-12);
  EXPECT_NEAR(unsigned_area, 3.0, 1e-12);
  // A comb of five teeth (22 corners): the same.
  std::vector<aq::Vec2> comb{{10, 0}, {10, 3}};
  for (int tooth = 4; tooth >= 0; --tooth) {
    comb.push_back({2.0 * tooth + 1.5, 3});
    comb.push_back({2.0 * tooth + 1.5, 1});
    comb.push_back({2.0 * tooth + 0.5, 1});
    comb.push_back({2.0 * tooth + 0.5, 3});
  }
  comb.push_back({0, 3});
  comb.push_back({0, 0});
  const aq::TriangleMesh comb_tris = aq::triangulate(tiltedPolygon(comb));
  ASSERT_EQ(comb_tris.triangles.size(), comb.size() - 2);
  const double comb_area = 10 * 3 - 5 * 1 * 2;
  EXPECT_NEAR(signedArea(comb_tris, kTiltedNormal, &unsigned_area), comb_area, 1e-9);
  EXPECT_NEAR(unsigned_area, comb_area, 1e-9);
}

TEST(Triangulate, AConvexPolygonIsAFanFromItsFirstCorner) {
  std::vector<aq::Vec2> hexagon;
  for (int i = 0; i < 6; ++i) hexagon.push_back({std::cos(i * M_PI / 3), std::sin(i * M_PI / 3)});
  const aq::TriangleMesh tris = aq::triangulate(tiltedPolygon(hexagon));
  ASSERT_EQ(tris.triangles.size(), 4u);
  for (const auto& t : tris.triangles) EXPECT_EQ(t[0], 0);
}
