#include "mesh.h"

namespace aq {

BoundingBox boundingBox(const std::vector<Vec3>& points) {
  BoundingBox box;
  if (points.empty()) return box;
  box.min = box.max = points.front();
  for (const Vec3& p : points) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

TriangleMesh triangulate(const PolygonMesh& mesh) {
  TriangleMesh out;
  out.positions = mesh.positions;
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const int* v = mesh.face(f);
    const int n = mesh.faceSize(f);
    if (n == 4) {
      // Split a quad along its shorter diagonal: better for viewers and metrics.
      const double d02 = (mesh.positions[v[0]] - mesh.positions[v[2]]).squaredNorm();
      const double d13 = (mesh.positions[v[1]] - mesh.positions[v[3]]).squaredNorm();
      if (d13 < d02) {
        out.triangles.push_back({v[1], v[2], v[3]});
        out.triangles.push_back({v[1], v[3], v[0]});
        continue;
      }
    }
    for (int i = 1; i + 1 < n; ++i) out.triangles.push_back({v[0], v[i], v[i + 1]});
  }
  return out;
}

PolygonMesh toPolygonMesh(const TriangleMesh& mesh) {
  PolygonMesh out;
  out.positions = mesh.positions;
  out.indices.reserve(mesh.triangles.size() * 3);
  out.offsets.reserve(mesh.triangles.size() + 1);
  for (const auto& t : mesh.triangles) out.addFace({t[0], t[1], t[2]});
  return out;
}

double triangleArea(const TriangleMesh& mesh, int f) {
  const auto& t = mesh.triangles[f];
  const Vec3& a = mesh.positions[t[0]];
  return 0.5 * (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a).norm();
}

Vec3 polygonNormal(const std::vector<Vec3>& positions, const int* face, int n) {
  Vec3 normal = Vec3::Zero();
  for (int i = 0; i < n; ++i) normal += positions[face[i]].cross(positions[face[(i + 1) % n]]);
  return normal;
}

double surfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (int f = 0; f < mesh.numFaces(); ++f) area += triangleArea(mesh, f);
  return area;
}

TriangleMesh subMesh(const TriangleMesh& mesh, const std::vector<int>& faces) {
  std::vector<int> local(mesh.numVertices(), -1);
  TriangleMesh out;
  for (int f : faces) {
    std::array<int, 3> tri;
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[f][k];
      if (local[v] < 0) {
        local[v] = out.numVertices();
        out.positions.push_back(mesh.positions[v]);
      }
      tri[k] = local[v];
    }
    out.triangles.push_back(tri);
  }
  return out;
}

}  // namespace aq
