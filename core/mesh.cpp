#include "mesh.h"

#include <algorithm>
#include <numeric>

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

namespace {

// Whether the triangle (a, b, c) faces the way `normal` does.
bool facesAlong(const std::vector<Vec3>& p, int a, int b, int c, const Vec3& normal) {
  return (p[b] - p[a]).cross(p[c] - p[a]).dot(normal) > 0;
}

// How well the triangle (a, b, c) faces along `normal`: the cosine between them.
double alignment(const std::vector<Vec3>& p, int a, int b, int c, const Vec3& normal) {
  const Vec3 n = (p[b] - p[a]).cross(p[c] - p[a]);
  const double len = n.norm() * normal.norm();
  return len > 0 ? n.dot(normal) / len : -1.0;
}

// A quad along its shorter diagonal where both triangles face the way the
// quad does, else along the other one where that holds (a non-convex quad:
// the shorter diagonal can run outside it, and its triangles overlap), else
// (a quad folded over a crease) along the diagonal whose worse triangle
// faces the quad best.
void triangulateQuad(const std::vector<Vec3>& p, const int* v,
                     std::vector<std::array<int, 3>>& out) {
  const Vec3 normal = polygonNormal(p, v, 4);
  const bool short13 = (p[v[1]] - p[v[3]]).squaredNorm() < (p[v[0]] - p[v[2]]).squaredNorm();
  auto valid = [&](int s) {  // the diagonal from v[s] to v[s + 2]
    return facesAlong(p, v[s], v[s + 1], v[(s + 2) % 4], normal) &&
           facesAlong(p, v[s], v[(s + 2) % 4], v[(s + 3) % 4], normal);
  };
  auto worst = [&](int s) {
    return std::min(alignment(p, v[s], v[s + 1], v[(s + 2) % 4], normal),
                    alignment(p, v[s], v[(s + 2) % 4], v[(s + 3) % 4], normal));
  };
  const int first = short13 ? 1 : 0, second = 1 - first;
  int s = first;
  if (!valid(first) && (valid(second) || worst(second) > worst(first))) s = second;
  out.push_back({v[s], v[s + 1], v[(s + 2) % 4]});
  out.push_back({v[s], v[(s + 2) % 4], v[(s + 3) % 4]});
}

// A polygon as a fan from its first corner where every triangle of the fan
// faces the way the polygon does (a convex one), else by ear clipping in
// the plane of its Newell normal. Either way an n-gon gives n − 2 triangles.
void triangulatePolygon(const std::vector<Vec3>& p, const int* v, int n,
                        std::vector<std::array<int, 3>>& out) {
  const Vec3 normal = polygonNormal(p, v, n);
  bool convex = true;
  for (int i = 1; i + 1 < n && convex; ++i) convex = facesAlong(p, v[0], v[i], v[i + 1], normal);
  if (convex || !(normal.squaredNorm() > 0)) {
    for (int i = 1; i + 1 < n; ++i) out.push_back({v[0], v[i], v[i + 1]});
    return;
  }
  const Vec3 u = normal.unitOrthogonal(), w = normal.normalized().cross(u);
  std::vector<Vec2> xy;
  for (int i = 0; i < n; ++i) xy.emplace_back(p[v[i]].dot(u), p[v[i]].dot(w));
  for (const auto& t : earClipping(xy)) out.push_back({v[t[0]], v[t[1]], v[t[2]]});
}

}  // namespace

std::vector<std::array<int, 3>> earClipping(const std::vector<Vec2>& xy) {
  std::vector<std::array<int, 3>> tris;
  std::vector<int> ring(xy.size());
  std::iota(ring.begin(), ring.end(), 0);
  auto cross = [&](int a, int b, int c) {
    const Vec2 p = xy[b] - xy[a], q = xy[c] - xy[a];
    return p.x() * q.y() - p.y() * q.x();
  };
  while (ring.size() > 3) {
    const int n = static_cast<int>(ring.size());
    int best = -1;
    double best_score = -1e300;
    for (int i = 0; i < n; ++i) {
      const int a = ring[(i + n - 1) % n], b = ring[i], c = ring[(i + 1) % n];
      const double turn = cross(a, b, c);
      if (!(turn > 0)) continue;
      bool empty = true;
      for (int j = 0; j < n && empty; ++j) {
        const int q = ring[j];
        if (q == a || q == b || q == c) continue;
        if (xy[q] == xy[a] || xy[q] == xy[b] || xy[q] == xy[c]) continue;  // a corner twice
        empty = !(cross(a, b, q) >= 0 && cross(b, c, q) >= 0 && cross(c, a, q) >= 0);
      }
      if (!empty) continue;
      // The roundest ear: area over the squared longest side.
      const double l2 = std::max({(xy[b] - xy[a]).squaredNorm(), (xy[c] - xy[b]).squaredNorm(),
                                  (xy[a] - xy[c]).squaredNorm()});
      const double score = turn / std::max(l2, 1e-300);
      if (score > best_score) {
        best_score = score;
        best = i;
      }
    }
    if (best < 0) best = 0;  // rounding left no convex ear: clip anyway (the topology holds)
    tris.push_back({ring[(best + n - 1) % n], ring[best], ring[(best + 1) % n]});
    ring.erase(ring.begin() + best);
  }
  if (ring.size() == 3) tris.push_back({ring[0], ring[1], ring[2]});
  return tris;
}

void triangulateFace(const std::vector<Vec3>& positions, const int* face, int n,
                     std::vector<std::array<int, 3>>& triangles) {
  if (n == 4)
    triangulateQuad(positions, face, triangles);
  else
    triangulatePolygon(positions, face, n, triangles);
}

double faceArea(const std::vector<Vec3>& positions, const int* face, int n) {
  std::vector<std::array<int, 3>> triangles;
  triangulateFace(positions, face, n, triangles);
  double area = 0;
  for (const auto& t : triangles)
    area +=
        0.5 * (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]).norm();
  return area;
}

TriangleMesh triangulate(const PolygonMesh& mesh) {
  TriangleMesh out;
  out.positions = mesh.positions;
  for (int f = 0; f < mesh.numFaces(); ++f)
    triangulateFace(mesh.positions, mesh.face(f), mesh.faceSize(f), out.triangles);
  return out;
}

std::map<std::pair<int, int>, int> facesOfDirectedEdges(const PolygonMesh& mesh) {
  std::map<std::pair<int, int>, int> face_of_edge;
  for (int f = 0; f < mesh.numFaces(); ++f)
    for (int i = 0, n = mesh.faceSize(f); i < n; ++i) {
      const auto inserted =
          face_of_edge.emplace(std::make_pair(mesh.face(f)[i], mesh.face(f)[(i + 1) % n]), f);
      if (!inserted.second) inserted.first->second = -1;
    }
  return face_of_edge;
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
