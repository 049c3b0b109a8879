// The pure-quad split on hand-made meshes: known counts (V + E + F), known
// positions, orientation, manifoldness, topology, and the placement of the
// new points on a surface. Then makePureQuads (the --quads-only output):
// known midpoint counts on strips, and closed and open meshes with odd faces
// scattered over them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "errors.h"
#include "quad_split.h"
#include "shapes.h"
#include "topology.h"

namespace {

aq::PolygonMesh polygon(int n, double radius = 1.0) {
  aq::PolygonMesh m;
  std::vector<int> face;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    m.positions.emplace_back(radius * std::cos(a), radius * std::sin(a), 0.0);
    face.push_back(i);
  }
  m.addFace(face);
  return m;
}

// Newell normal of face f.
aq::Vec3 faceNormal(const aq::PolygonMesh& m, int f) {
  aq::Vec3 n = aq::Vec3::Zero();
  for (int i = 0; i < m.faceSize(f); ++i)
    n += m.positions[m.face(f)[i]].cross(m.positions[m.face(f)[(i + 1) % m.faceSize(f)]]);
  return n;
}

aq::PolygonMesh polygonsOf(const aq::TriangleMesh& t) {
  aq::PolygonMesh m;
  m.positions = t.positions;
  for (const auto& tri : t.triangles) m.addFace({tri[0], tri[1], tri[2]});
  return m;
}

// Largest corner angle of face f (radians).
double largestCorner(const aq::PolygonMesh& m, int f) {
  double worst = 0;
  const int n = m.faceSize(f);
  for (int i = 0; i < n; ++i) {
    const aq::Vec3& p = m.positions[m.face(f)[i]];
    const aq::Vec3 a = m.positions[m.face(f)[(i + n - 1) % n]] - p;
    const aq::Vec3 b = m.positions[m.face(f)[(i + 1) % n]] - p;
    worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)));
  }
  return worst;
}

void expectAllQuads(const aq::PolygonMesh& m) {
  for (int f = 0; f < m.numFaces(); ++f) EXPECT_EQ(m.faceSize(f), 4) << "face " << f;
}

// Same topology, valid (manifold, oriented), every face a quad.
void expectTopologyKept(const aq::PolygonMesh& before, const aq::PolygonMesh& after) {
  const aq::PolygonMeshCheck a = aq::checkPolygonMesh(before), b = aq::checkPolygonMesh(after);
  EXPECT_TRUE(b.valid()) << "nonmanifold " << b.nonmanifold_edges << " inconsistent "
                         << b.inconsistent_edges << " degenerate " << b.degenerate_faces;
  EXPECT_EQ(b.euler_characteristic, a.euler_characteristic);
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
  // Every boundary edge is halved.
  EXPECT_EQ(b.boundary_edges, 2 * a.boundary_edges);
  expectAllQuads(after);
}

}  // namespace

TEST(QuadSplit, TriangleBecomesThreeQuads) {
  const aq::PolygonMesh tri = polygon(3);
  const aq::PolygonMesh q = aq::splitIntoQuads(tri);
  ASSERT_EQ(q.numVertices(), 3 + 3 + 1);
  ASSERT_EQ(q.numFaces(), 3);
  expectTopologyKept(tri, q);
  // Midpoints in side order, then the centre.
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(q.positions[3 + i].isApprox(0.5 * (tri.positions[i] + tri.positions[(i + 1) % 3])));
  EXPECT_LT(q.positions[6].norm(), 1e-15);
  // Corner i's quad: corner, next midpoint, centre, previous midpoint.
  const std::vector<int> expected = {0, 3, 6, 5, 1, 4, 6, 3, 2, 5, 6, 4};
  EXPECT_EQ(q.indices, expected);
  for (int f = 0; f < 3; ++f) EXPECT_GT(faceNormal(q, f).z(), 0) << "orientation of quad " << f;
}

TEST(QuadSplit, QuadAndPentagon) {
  for (int n : {4, 5, 7}) {
    const aq::PolygonMesh p = polygon(n);
    const aq::PolygonMesh q = aq::splitIntoQuads(p);
    EXPECT_EQ(q.numVertices(), 2 * n + 1) << n;
    EXPECT_EQ(q.numFaces(), n) << n;
    expectTopologyKept(p, q);
    double area = 0;
    for (int f = 0; f < q.numFaces(); ++f) {
      EXPECT_GT(faceNormal(q, f).z(), 0) << n;
      area += 0.5 * faceNormal(q, f).z();
    }
    EXPECT_NEAR(area, 0.5 * faceNormal(p, 0).z(), 1e-12) << "a planar split keeps the area";
  }
}

TEST(QuadSplit, MeshWithBoundaryAndMixedFaces) {
  // A 2 x 1 strip of quads with a triangle and a pentagon attached: V 9, E 12, F 4.
  aq::PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0},   {2, 0, 0},   {0, 1, 0},  {1, 1, 0},
                 {2, 1, 0}, {3, 0.5, 0}, {0.5, 2, 0}, {1.5, 2, 0}};
  m.addFace({0, 1, 4, 3});
  m.addFace({1, 2, 5, 4});
  m.addFace({2, 6, 5});
  m.addFace({3, 4, 5, 8, 7});
  const aq::PolygonMeshCheck check = aq::checkPolygonMesh(m);
  ASSERT_EQ(check.edges, 12);
  ASSERT_EQ(check.boundary_loops, 1);
  const aq::PolygonMesh q = aq::splitIntoQuads(m);
  EXPECT_EQ(q.numVertices(), 9 + 12 + 4);
  EXPECT_EQ(q.numFaces(), 4 + 4 + 3 + 5);
  expectTopologyKept(m, q);
  for (int f = 0; f < q.numFaces(); ++f) EXPECT_GT(faceNormal(q, f).z(), 0);
  // Shared edges get one midpoint: the sides 1-4 of faces 0 and 1 meet there.
  int uses = 0;
  const aq::Vec3 mid(1, 0.5, 0);
  for (int v = 0; v < q.numVertices(); ++v)
    if ((q.positions[v] - mid).norm() < 1e-12) ++uses;
  EXPECT_EQ(uses, 1);
}

TEST(QuadSplit, ClosedMeshStaysClosedAndOriented) {
  // Cube (V 8, E 12, F 6) and a tetrahedron (4, 6, 4), one mesh of two parts.
  aq::PolygonMesh m;
  m.positions = {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}, {1, 0, 0}, {1, 0, 1},
                 {1, 1, 1}, {1, 1, 0}, {3, 0, 0}, {4, 0, 0}, {3, 1, 0}, {3, 0, 1}};
  for (const std::vector<int>& f : std::vector<std::vector<int>>{{0, 1, 2, 3},
                                                                 {7, 6, 5, 4},
                                                                 {0, 4, 5, 1},
                                                                 {1, 5, 6, 2},
                                                                 {2, 6, 7, 3},
                                                                 {3, 7, 4, 0},
                                                                 {8, 10, 9},
                                                                 {8, 9, 11},
                                                                 {9, 10, 11},
                                                                 {8, 11, 10}})
    m.addFace(f);
  const aq::PolygonMesh q = aq::splitIntoQuads(m);
  EXPECT_EQ(q.numVertices(), (8 + 12 + 6) + (4 + 6 + 4));
  EXPECT_EQ(q.numFaces(), 24 + 12);
  expectTopologyKept(m, q);
  EXPECT_EQ(aq::checkPolygonMesh(q).components, 2);
  EXPECT_EQ(aq::checkPolygonMesh(q).euler_characteristic, 4);
}

TEST(QuadSplit, NewPointsLandOnTheSurface) {
  // An octahedron's faces split with the unit sphere as the surface: every
  // new point moves from inside the sphere onto it.
  const aq::TriangleMesh sphere = aq::shapes::icosphere(5);
  aq::PolygonMesh octahedron;
  octahedron.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const std::vector<int>& f : std::vector<std::vector<int>>{
           {0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}})
    octahedron.addFace(f);
  aq::QuadSplitOptions on_sphere;
  on_sphere.surface = &sphere;
  const aq::PolygonMesh flat = aq::splitIntoQuads(octahedron);
  for (int smoothing : {0, 3}) {
    on_sphere.smoothing_rounds = smoothing;
    const aq::PolygonMesh round = aq::splitIntoQuads(octahedron, on_sphere);
    ASSERT_EQ(round.numVertices(), flat.numVertices());
    expectTopologyKept(octahedron, round);
    for (int v = 6; v < round.numVertices(); ++v) {
      EXPECT_LT(flat.positions[v].norm(), 0.9) << v;
      // The icosphere's faces lie within 2e-4 inside the unit sphere.
      EXPECT_NEAR(round.positions[v].norm(), 1.0, 3e-4) << v;
    }
    for (int v = 0; v < 6; ++v) EXPECT_EQ(round.positions[v], octahedron.positions[v]);
  }
  // Smoothing moves points along the surface, not away: an edge point stays
  // near where the octahedron's symmetry puts it (the icosphere is not symmetric).
  const aq::PolygonMesh smoothed = aq::splitIntoQuads(octahedron, on_sphere);
  const aq::Vec3 mid = aq::Vec3(1, 1, 0).normalized();
  double nearest = 1;
  for (int v = 6; v < smoothed.numVertices(); ++v)
    nearest = std::min(nearest, (smoothed.positions[v] - mid).norm());
  EXPECT_LT(nearest, 0.01);
}

TEST(QuadSplit, PointsDoNotJumpToAnotherSheetOrFar) {
  const aq::PolygonMesh square = polygon(4);  // faces +z
  aq::TriangleMesh below;                     // a sheet 0.1 below, facing -z
  below.positions = {{-5, -5, -0.1}, {5, -5, -0.1}, {0, 5, -0.1}};
  below.triangles = {{0, 2, 1}};
  aq::QuadSplitOptions options;
  options.surface = &below;
  options.smoothing_rounds = 0;
  aq::PolygonMesh q = aq::splitIntoQuads(square, options);
  for (int v = 4; v < q.numVertices(); ++v) EXPECT_EQ(q.positions[v].z(), 0.0) << "other sheet";
  below.triangles = {{0, 1, 2}};  // facing +z: the points move onto it
  q = aq::splitIntoQuads(square, options);
  for (int v = 4; v < q.numVertices(); ++v) EXPECT_NEAR(q.positions[v].z(), -0.1, 1e-12);
  for (aq::Vec3& p : below.positions) p.z() = -3;  // farther than half an edge: stay
  q = aq::splitIntoQuads(square, options);
  for (int v = 4; v < q.numVertices(); ++v) EXPECT_EQ(q.positions[v].z(), 0.0) << "too far";
}

TEST(QuadSplit, BoundaryMidpointsStayOnTheBoundary) {
  // A flat grid, split with itself as the surface: boundary midpoints keep
  // their place through the smoothing (it must not pull the border in).
  const aq::TriangleMesh grid = aq::shapes::grid(8);
  const aq::PolygonMesh mesh = aq::toPolygonMesh(grid);
  aq::QuadSplitOptions options;
  options.surface = &grid;
  options.smoothing_rounds = 5;
  const aq::PolygonMesh q = aq::splitIntoQuads(mesh, options);
  expectTopologyKept(mesh, q);
  const aq::BoundingBox before = aq::boundingBox(mesh.positions),
                        after = aq::boundingBox(q.positions);
  EXPECT_EQ(before.min, after.min);
  EXPECT_EQ(before.max, after.max);
  int on_border = 0;
  for (int v = mesh.numVertices(); v < q.numVertices(); ++v) {
    const aq::Vec3& p = q.positions[v];
    on_border += p.x() == 0 || p.y() == 0 || p.x() == 1 || p.y() == 1;
  }
  EXPECT_EQ(on_border, 4 * 8) << "one midpoint per boundary edge, on the border";
}

TEST(QuadSplit, RejectsDegenerateFaces) {
  aq::PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}};
  m.addFace({0, 1});
  EXPECT_THROW(aq::splitIntoQuads(m), aq::InvalidInputError);
  m.offsets = {0};
  m.indices.clear();
  m.addFace({0, 1, 5});
  EXPECT_THROW(aq::splitIntoQuads(m), aq::InvalidInputError);
}

// Same topology, valid and oriented, pure quads; boundary edges may gain midpoints.
void expectPureQuadsOf(const aq::PolygonMesh& before, const aq::PolygonMesh& after,
                       const aq::QuadSplitOptions& options = {}) {
  const aq::PolygonMeshCheck a = aq::checkPolygonMesh(before), b = aq::checkPolygonMesh(after);
  EXPECT_TRUE(b.valid()) << "nonmanifold " << b.nonmanifold_edges << " vertices "
                         << b.nonmanifold_vertices << " inconsistent " << b.inconsistent_edges
                         << " degenerate " << b.degenerate_faces;
  EXPECT_EQ(b.euler_characteristic, a.euler_characteristic);
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
  expectAllQuads(after);
  EXPECT_EQ(aq::pureQuadVertexCount(before, options), after.numVertices());
}

TEST(PureQuads, QuadsStayAsTheyAre) {
  aq::PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}};
  m.addFace({0, 1, 4, 3});
  m.addFace({1, 2, 5, 4});
  const aq::PolygonMesh q = aq::makePureQuads(m);
  EXPECT_EQ(q.positions, m.positions);
  EXPECT_EQ(q.indices, m.indices);
}

TEST(PureQuads, TwoTrianglesSideBySideBecomeOneQuad) {
  aq::PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.addFace({0, 1, 2});
  m.addFace({0, 2, 3});
  const aq::PolygonMesh q = aq::makePureQuads(m);
  ASSERT_EQ(q.numFaces(), 1);
  EXPECT_EQ(q.numVertices(), 4);
  expectPureQuadsOf(m, q);
  EXPECT_GT(faceNormal(q, 0).z(), 0);
}

// A strip: triangle, `quads` quads, triangle; the left triangle flagged.
aq::PolygonMesh triangleEndedStrip(int quads) {
  aq::PolygonMesh m;
  for (int i = 0; i <= quads; ++i) {
    m.positions.emplace_back(i, 0, 0);
    m.positions.emplace_back(i, 1, 0);
  }
  m.positions.emplace_back(-1, 0.5, 0);         // the left triangle's apex
  m.positions.emplace_back(quads + 1, 0.5, 0);  // the right one's
  const int left = 2 * quads + 2, right = left + 1;
  m.addFace({left, 0, 1});
  for (int i = 0; i < quads; ++i) m.addFace({2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1});
  m.addFace({2 * quads, right, 2 * quads + 1});
  return m;
}

TEST(PureQuads, OddFacesTakeTheFewestMidpoints) {
  // Without strip joins, far apart (four quads between them), each triangle
  // takes a midpoint on its own boundary side: two points, where the path
  // across the strip would cut every quad in two with five.
  const aq::PolygonMesh m = triangleEndedStrip(4);
  std::vector<char> flags = {1, 0, 0, 0, 0, 0};
  aq::QuadSplitOptions midpoints_only;
  midpoints_only.max_strip_faces = 0;
  const aq::PolygonMesh q = aq::makePureQuads(m, &flags, midpoints_only);
  EXPECT_EQ(q.numVertices(), 12 + 2);
  EXPECT_EQ(q.numFaces(), 6);
  expectPureQuadsOf(m, q, midpoints_only);
  ASSERT_EQ(flags.size(), static_cast<size_t>(q.numFaces()));
  int flagged = 0;
  for (char f : flags) flagged += f;
  EXPECT_EQ(flagged, 1) << "the left triangle's flag goes to its quad";
  for (int f = 0; f < q.numFaces(); ++f) {
    EXPECT_GT(faceNormal(q, f).z(), 0) << "orientation of face " << f;
    EXPECT_LT(largestCorner(q, f), 0.97 * M_PI) << "face " << f << " is flat at a corner";
  }
}

TEST(PureQuads, OddFacesAFewFacesApartJoinAcrossTheStripBetweenThem) {
  // Two triangles with 1 to 4 quads between them: the strip is cut into one
  // quad fewer than its faces along diagonals, with no new point; 5 quads
  // between them are past max_strip_faces and take midpoints.
  for (int quads = 1; quads <= 5; ++quads) {
    const aq::PolygonMesh m = triangleEndedStrip(quads);
    std::vector<char> flags(m.numFaces(), 1);
    const aq::PolygonMesh q = aq::makePureQuads(m, &flags);
    expectPureQuadsOf(m, q);
    ASSERT_EQ(flags.size(), static_cast<size_t>(q.numFaces()));
    if (quads <= aq::QuadSplitOptions().max_strip_faces) {
      EXPECT_EQ(q.numVertices(), m.numVertices()) << quads;
      EXPECT_EQ(q.numFaces(), quads + 1) << quads;
    } else {
      EXPECT_GT(q.numVertices(), m.numVertices()) << quads;
    }
    EXPECT_EQ(flags, std::vector<char>(q.numFaces(), 1)) << quads;
    for (int f = 0; f < q.numFaces(); ++f) {
      EXPECT_GT(faceNormal(q, f).z(), 0) << quads << " quads, face " << f;
      EXPECT_LT(largestCorner(q, f), 2.8) << quads << " quads, face " << f;
    }
  }
}

TEST(PureQuads, AStripAlongACurvedRimIsNotCutAcrossTheCurve) {
  // Five faces of suzanne's ear at 4000 vertices (uniform mode): a triangle
  // on the ear, three quads along its rim (0.04 wide, curved) and a
  // triangle. Cut along diagonals their union's quads chord the rim's curve,
  // up to 0.39 of a side off it (the Hausdorff distance 0.013 -> 0.026).
  aq::PolygonMesh m;
  m.positions = {{-2.6234, 1.6218, 4.7550}, {-2.6466, 1.6654, 4.7614}, {-2.5869, 1.5307, 4.7587},
                 {-2.6645, 1.6478, 4.7971}, {-2.6108, 1.5227, 4.7966}, {-2.6630, 1.3453, 4.7954},
                 {-2.6360, 1.3408, 4.7538}, {-2.7800, 1.2817, 4.7793}, {-2.7749, 1.2591, 4.7369},
                 {-2.7234, 1.2772, 4.7406}};
  m.addFace({1, 3, 4, 2});
  m.addFace({2, 0, 1});
  m.addFace({2, 4, 5, 6});
  m.addFace({6, 5, 7, 8});
  m.addFace({8, 9, 6});
  const aq::PolygonMesh q = aq::makePureQuads(m);
  expectPureQuadsOf(m, q);
  aq::TriangleMesh faces;
  faces.positions = m.positions;
  for (int f = 0; f < m.numFaces(); ++f)
    aq::triangulateFace(m.positions, m.face(f), m.faceSize(f), faces.triangles);
  const aq::AabbTree tree(faces);
  for (int f = 0; f < q.numFaces(); ++f) {
    aq::Vec3 centre = aq::Vec3::Zero();
    double side = 0;
    for (int k = 0; k < 4; ++k) {
      centre += 0.25 * q.positions[q.face(f)[k]];
      side += 0.25 * (q.positions[q.face(f)[(k + 1) % 4]] - q.positions[q.face(f)[k]]).norm();
    }
    EXPECT_LT(tree.closestPoint(centre).distance(), 0.1 * side) << "face " << f;
  }
}

TEST(PureQuads, AFlatTriangleGoesBackIntoItsPentagon) {
  // A line ends at (0.95, 1) on the line x = 1: the cell right of it was a
  // pentagon with that corner flat, cut into a quad and a flat triangle (a
  // corner of 174°). Rows of quads above and below leave the cell one side
  // on the boundary, opposite the flat corner. Back in its pentagon, the
  // triangle's corner takes the midpoint of that side: two quads with
  // corners near 90°, one new point. As a triangle of its own it became a
  // quad flat at that corner.
  aq::PolygonMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0},  {2, 0, 0},  {0, 1, 0},  {0.95, 1, 0}, {0, 2, 0}, {1, 2, 0},
                 {2, 2, 0}, {0, -1, 0}, {1, -1, 0}, {2, -1, 0}, {0, 3, 0},    {1, 3, 0}, {2, 3, 0}};
  m.addFace({0, 1, 4, 3});
  m.addFace({3, 4, 6, 5});
  m.addFace({1, 2, 7, 6});
  m.addFace({1, 6, 4});  // the flat triangle
  m.addFace({8, 9, 1, 0});
  m.addFace({9, 10, 2, 1});
  m.addFace({5, 6, 12, 11});
  m.addFace({6, 7, 13, 12});
  const aq::PolygonMesh q = aq::makePureQuads(m);
  expectPureQuadsOf(m, q);
  EXPECT_EQ(q.numVertices(), m.numVertices() + 1);
  for (int f = 0; f < q.numFaces(); ++f) EXPECT_LT(largestCorner(q, f), 0.75 * M_PI) << f;
  aq::QuadSplitOptions unmerged;
  unmerged.min_flat_corner = M_PI;
  const aq::PolygonMesh flat = aq::makePureQuads(m, nullptr, unmerged);
  expectPureQuadsOf(m, flat, unmerged);
  double largest = 0;
  for (int f = 0; f < flat.numFaces(); ++f) largest = std::max(largest, largestCorner(flat, f));
  EXPECT_GT(largest, 0.9 * M_PI);
}

TEST(PureQuads, ALoneOddFaceTakesAMidpointOnTheBoundary) {
  for (int n : {3, 5, 7}) {
    const aq::PolygonMesh p = polygon(n);
    const aq::PolygonMesh q = aq::makePureQuads(p);
    expectPureQuadsOf(p, q);
    for (int f = 0; f < q.numFaces(); ++f) EXPECT_GT(faceNormal(q, f).z(), 0) << n;
  }
  // The triangle's quad is not flat at its new corner.
  const aq::PolygonMesh q = aq::makePureQuads(polygon(3));
  ASSERT_EQ(q.numFaces(), 1);
  EXPECT_EQ(q.numVertices(), 4);
  EXPECT_LT(largestCorner(q, 0), 0.97 * M_PI);
}

TEST(PureQuads, ClosedTriangleMeshes) {
  // Every face odd: pairs across edges and paths, a closed pure-quad mesh.
  for (int level : {0, 1, 2}) {
    const aq::PolygonMesh m = polygonsOf(aq::shapes::icosphere(level));
    const aq::PolygonMesh q = aq::makePureQuads(m);
    expectPureQuadsOf(m, q);
    EXPECT_EQ(aq::checkPolygonMesh(q).boundary_edges, 0);
    // Far fewer points than a split of every face (V + E + F).
    EXPECT_LT(q.numVertices(), m.numVertices() + m.numFaces() / 2 + 1) << level;
  }
  // Neighbours are paired first, over the whole mesh: most triangles pair
  // with one beside them, and few paths are left. Pairing each face in turn
  // with its nearest open one added 132 points at level 2 and 574 at level
  // 3 (0.41 and 0.45 per face); now 24 and 225.
  for (int level : {2, 3}) {
    const aq::PolygonMesh m = polygonsOf(aq::shapes::icosphere(level));
    const aq::PolygonMesh q = aq::makePureQuads(m);
    expectPureQuadsOf(m, q);
    EXPECT_LT(q.numVertices() - m.numVertices(), m.numFaces() / 5) << level;
  }
}

TEST(PureQuads, OddFacesScatteredOverQuadMeshes) {
  // A torus and an open cylinder of quads with random quads cut into two
  // triangles: every face comes out a quad and the topology stays.
  std::mt19937 rng(7);
  for (int shape = 0; shape < 2; ++shape)
    for (int trial = 0; trial < 10; ++trial) {
      const int nu = 16, nv = 8;
      aq::PolygonMesh m;
      for (int j = 0; j < nv + (shape == 1); ++j)
        for (int i = 0; i < nu; ++i) {
          const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
          if (shape == 0)
            m.positions.emplace_back((2 + 0.5 * std::cos(v)) * std::cos(u),
                                     (2 + 0.5 * std::cos(v)) * std::sin(u), 0.5 * std::sin(v));
          else
            m.positions.emplace_back(std::cos(u), std::sin(u), 0.3 * j);
        }
      auto at = [&](int i, int j) { return (j % (nv + (shape == 1))) * nu + (i % nu); };
      std::bernoulli_distribution cut(0.15);
      for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
          const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
          if (cut(rng)) {
            m.addFace({a, b, c});
            m.addFace({a, c, d});
          } else {
            m.addFace({a, b, c, d});
          }
        }
      const aq::PolygonMesh q = aq::makePureQuads(m);
      expectPureQuadsOf(m, q);
    }
}

TEST(PureQuads, FlaggedOnlyChangesTheFlaggedFaces) {
  // A strip of six triangles (three squares cut along a diagonal) beside a
  // strip of quads; the left and the right pair are flagged, the middle pair
  // is not.
  aq::PolygonMesh m;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; j <= 2; ++j) m.positions.emplace_back(i, j, 0);
  auto at = [](int i, int j) { return 3 * i + j; };
  std::vector<char> flags;
  for (int i = 0; i < 3; ++i) {
    m.addFace({at(i, 0), at(i + 1, 0), at(i + 1, 1), at(i, 1)});  // quads, unflagged
    flags.push_back(0);
    m.addFace({at(i, 1), at(i + 1, 1), at(i + 1, 2)});
    m.addFace({at(i, 1), at(i + 1, 2), at(i, 2)});
    flags.push_back(i != 1);
    flags.push_back(i != 1);
  }
  std::vector<char> out_flags = flags;
  const aq::PolygonMesh q = aq::makePureQuads(m, &out_flags, {}, true);
  ASSERT_EQ(out_flags.size(), static_cast<size_t>(q.numFaces()));
  const aq::PolygonMeshCheck a = aq::checkPolygonMesh(m), b = aq::checkPolygonMesh(q);
  EXPECT_TRUE(b.valid());
  EXPECT_EQ(b.euler_characteristic, a.euler_characteristic);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
  // The flagged pairs became one quad each; the unflagged pair stays two triangles.
  int triangles = 0, quads = 0;
  for (int f = 0; f < q.numFaces(); ++f) {
    triangles += q.faceSize(f) == 3;
    quads += q.faceSize(f) == 4;
    if (q.faceSize(f) == 3) {
      EXPECT_EQ(out_flags[f], 0) << "only the unflagged triangles stay";
    }
  }
  EXPECT_EQ(triangles, 2);
  EXPECT_EQ(quads, 3 + 2);
  EXPECT_EQ(q.numVertices(), m.numVertices());
  // Without a flag per face it is refused.
  std::vector<char> none;
  EXPECT_THROW(aq::makePureQuads(m, &none, {}, true), aq::InvalidInputError);
}
