#include "shapes.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <map>

namespace aq::shapes {
namespace {
constexpr double kPi = 3.14159265358979323846;

int midpoint(TriangleMesh& mesh, std::map<std::pair<int, int>, int>& cache, int a, int b, bool project) {
  const auto key = std::minmax(a, b);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Vec3 p = 0.5 * (mesh.positions[a] + mesh.positions[b]);
  if (project) p.normalize();
  mesh.positions.push_back(p);
  const int id = mesh.numVertices() - 1;
  cache.emplace(key, id);
  return id;
}

TriangleMesh split(const TriangleMesh& in, bool project) {
  TriangleMesh out;
  out.positions = in.positions;
  std::map<std::pair<int, int>, int> cache;
  for (const auto& t : in.triangles) {
    const int ab = midpoint(out, cache, t[0], t[1], project);
    const int bc = midpoint(out, cache, t[1], t[2], project);
    const int ca = midpoint(out, cache, t[2], t[0], project);
    out.triangles.push_back({t[0], ab, ca});
    out.triangles.push_back({t[1], bc, ab});
    out.triangles.push_back({t[2], ca, bc});
    out.triangles.push_back({ab, bc, ca});
  }
  return out;
}
}  // namespace

TriangleMesh icosphere(int level) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh mesh;
  for (const auto& p : {Vec3(-1, t, 0), Vec3(1, t, 0), Vec3(-1, -t, 0), Vec3(1, -t, 0), Vec3(0, -1, t),
                        Vec3(0, 1, t), Vec3(0, -1, -t), Vec3(0, 1, -t), Vec3(t, 0, -1), Vec3(t, 0, 1),
                        Vec3(-t, 0, -1), Vec3(-t, 0, 1)})
    mesh.positions.push_back(p.normalized());
  mesh.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},   {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                    {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int i = 0; i < level; ++i) mesh = split(mesh, true);
  return mesh;
}

TriangleMesh torus(double R, double r, int nu, int nv) {
  TriangleMesh mesh;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      mesh.positions.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                                  r * std::sin(v));
    }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

TriangleMesh cylinder(double r, double height, int nu, int nv) {
  TriangleMesh mesh;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double u = 2 * kPi * i / nu;
      mesh.positions.emplace_back(r * std::cos(u), r * std::sin(u), height * j / nv);
    }
  auto id = [&](int i, int j) { return j * nu + (i + nu) % nu; };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

TriangleMesh cappedCylinder(double r, double height, int nu, int nv, int rings) {
  TriangleMesh mesh = cylinder(r, height, nu, nv);
  for (int end = 0; end < 2; ++end) {
    const double z = end ? height : 0.0;
    // Ring k (k = rings: the rim) of radius r k / rings; the centre last.
    std::vector<int> previous(nu);
    for (int i = 0; i < nu; ++i) previous[i] = (end ? nv * nu : 0) + i;  // the rim
    for (int k = rings - 1; k >= 1; --k) {
      std::vector<int> ring(nu);
      for (int i = 0; i < nu; ++i) {
        const double u = 2 * kPi * i / nu;
        ring[i] = mesh.numVertices();
        mesh.positions.emplace_back(r * k / rings * std::cos(u), r * k / rings * std::sin(u), z);
      }
      for (int i = 0; i < nu; ++i) {
        const int a = previous[i], b = previous[(i + 1) % nu];
        const int c = ring[(i + 1) % nu], d = ring[i];
        // Outward normals: -z at the bottom, +z at the top.
        if (end) {
          mesh.triangles.push_back({a, b, c});
          mesh.triangles.push_back({a, c, d});
        } else {
          mesh.triangles.push_back({a, c, b});
          mesh.triangles.push_back({a, d, c});
        }
      }
      previous = ring;
    }
    const int centre = mesh.numVertices();
    mesh.positions.emplace_back(0.0, 0.0, z);
    for (int i = 0; i < nu; ++i) {
      const int a = previous[i], b = previous[(i + 1) % nu];
      if (end)
        mesh.triangles.push_back({a, b, centre});
      else
        mesh.triangles.push_back({a, centre, b});
    }
  }
  return mesh;
}

TriangleMesh cube(int n) {
  TriangleMesh mesh;
  std::map<std::array<int, 3>, int> index;  // lattice point → vertex
  auto vertex = [&](const std::array<int, 3>& q) {
    const auto it = index.find(q);
    if (it != index.end()) return it->second;
    const int id = mesh.numVertices();
    mesh.positions.emplace_back(double(q[0]) / n, double(q[1]) / n, double(q[2]) / n);
    index.emplace(q, id);
    return id;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          std::array<int, 4> quad;
          const int di[4] = {0, 1, 1, 0}, dj[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> q{};
            q[axis] = side * n;
            q[u] = i + di[c];
            q[v] = j + dj[c];
            quad[c] = vertex(q);
          }
          // (u, v, axis) is right-handed: counter-clockwise seen from +axis.
          if (side == 0) std::swap(quad[1], quad[3]);
          mesh.triangles.push_back({quad[0], quad[1], quad[2]});
          mesh.triangles.push_back({quad[0], quad[2], quad[3]});
        }
    }
  return mesh;
}

TriangleMesh ellipsoid(double a, double b, double c, int level) {
  TriangleMesh mesh = icosphere(level);
  for (Vec3& p : mesh.positions) p = Vec3(a * p.x(), b * p.y(), c * p.z());
  return mesh;
}

TriangleMesh grid(int n) {
  TriangleMesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) mesh.positions.emplace_back(double(i) / n, double(j) / n, 0.0);
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      mesh.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return mesh;
}

TriangleMesh subdivide(const TriangleMesh& mesh) { return split(mesh, false); }

}  // namespace aq::shapes
