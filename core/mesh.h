// Plain mesh containers shared by every stage. Connectivity lives in
// topology.h; algorithms are free functions in their own modules.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <map>
#include <utility>
#include <vector>

namespace aq {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;

/// Indexed triangle mesh (may be a soup before clean()).
struct TriangleMesh {
  std::vector<Vec3> positions;
  std::vector<std::array<int, 3>> triangles;

  int numVertices() const { return static_cast<int>(positions.size()); }
  int numFaces() const { return static_cast<int>(triangles.size()); }
};

/// Polygon mesh: faces of any size, stored flat (face f is
/// indices[offsets[f] .. offsets[f+1])).
struct PolygonMesh {
  std::vector<Vec3> positions;
  std::vector<int> offsets{0};
  std::vector<int> indices;

  int numVertices() const { return static_cast<int>(positions.size()); }
  int numFaces() const { return static_cast<int>(offsets.size()) - 1; }
  int faceSize(int f) const { return offsets[f + 1] - offsets[f]; }
  const int* face(int f) const { return indices.data() + offsets[f]; }
  void addFace(const std::vector<int>& face) {
    indices.insert(indices.end(), face.begin(), face.end());
    offsets.push_back(static_cast<int>(indices.size()));
  }
};

/// Axis-aligned bounding box.
struct BoundingBox {
  Vec3 min = Vec3::Constant(0.0);
  Vec3 max = Vec3::Constant(0.0);
  double diagonal() const { return (max - min).norm(); }
  Vec3 center() const { return 0.5 * (min + max); }
};

BoundingBox boundingBox(const std::vector<Vec3>& points);

/// Area of triangle f.
double triangleArea(const TriangleMesh& mesh, int f);
/// Sum of the triangles' areas.
double surfaceArea(const TriangleMesh& mesh);
/// Newell's normal of the polygon with corners positions[face[0..n)]
/// (Σ p_i × p_i+1; length: twice its area for a planar one).
Vec3 polygonNormal(const std::vector<Vec3>& positions, const int* face, int n);

/// The given faces of a mesh with only the vertices they use (numbered in
/// order of first use).
TriangleMesh subMesh(const TriangleMesh& mesh, const std::vector<int>& faces);

/// Triangulates every polygon, each into faceSize − 2 triangles in face
/// order (for viewers, the glTF export and the error metrics): a quad along
/// its shorter diagonal unless a triangle of it would then face against the
/// quad (a non-convex quad), a convex polygon as a fan from its first corner,
/// any other by ear clipping in its Newell plane, so that no triangle lies
/// outside its polygon.
TriangleMesh triangulate(const PolygonMesh& mesh);
/// Every directed edge (from, to) of the faces, mapped to the face that runs
/// it; -1 where two faces run it the same way (a face turned over, or a
/// non-manifold edge), so that nothing is joined across it.
std::map<std::pair<int, int>, int> facesOfDirectedEdges(const PolygonMesh& mesh);
/// The triangles of one polygon, as triangulate() makes them, appended to `triangles`.
void triangulateFace(const std::vector<Vec3>& positions, const int* face, int n,
                     std::vector<std::array<int, 3>>& triangles);
/// Ear clipping of a simple polygon given counter-clockwise in the plane:
/// n − 2 triangles of indices into xy, the roundest ear (area over squared
/// longest side) first; a corner at the same point as an ear's corner (a
/// polygon through one vertex twice) does not block it, and where rounding
/// leaves no ear the first corner is clipped anyway.
std::vector<std::array<int, 3>> earClipping(const std::vector<Vec2>& xy);
/// The area of one polygon: of its triangles as triangulate() makes them.
double faceArea(const std::vector<Vec3>& positions, const int* face, int n);

/// Converts a triangle mesh to a polygon mesh (all faces of size 3).
PolygonMesh toPolygonMesh(const TriangleMesh& mesh);

}  // namespace aq
