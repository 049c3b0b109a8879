#include "curvature.h"

#include <algorithm>
#include <cmath>

#include "errors.h"

namespace aq {
namespace {

// A triangle is skipped when its area is below this fraction of its squared
// longest edge (a needle or a sliver of zero width has no normal).
constexpr double kDegenerateRatio = 1e-12;

// Corner (mixed Voronoi) areas of a triangle after Meyer et al. 2003, in the
// form of trimesh2: circumcentric where the triangle is non-obtuse, split by
// the obtuse corner's edges otherwise.
void cornerAreas(const Vec3 e[3], double area, double out[3]) {
  const double l2[3] = {e[0].squaredNorm(), e[1].squaredNorm(), e[2].squaredNorm()};
  // Barycentric weights of the circumcentre (negative: obtuse at that corner).
  const double ew[3] = {l2[0] * (l2[1] + l2[2] - l2[0]), l2[1] * (l2[2] + l2[0] - l2[1]),
                        l2[2] * (l2[0] + l2[1] - l2[2])};
  for (int i = 0; i < 3; ++i) {
    if (ew[i] <= 0.0) {
      const int a = (i + 1) % 3, b = (i + 2) % 3;
      out[a] = -0.25 * l2[b] * area / e[i].dot(e[b]);
      out[b] = -0.25 * l2[a] * area / e[i].dot(e[a]);
      out[i] = area - out[a] - out[b];
      return;
    }
  }
  const double s = 0.5 * area / (ew[0] + ew[1] + ew[2]);
  for (int i = 0; i < 3; ++i) out[i] = s * (ew[(i + 1) % 3] + ew[(i + 2) % 3]);
}

bool degenerate(const Vec3 e[3], double area) {
  const double l2 = std::max({e[0].squaredNorm(), e[1].squaredNorm(), e[2].squaredNorm()});
  return !(area > kDegenerateRatio * l2);
}

// Rotates a tangent vector of the plane with normal `from` into the plane with normal `to`
// (smallest rotation; Rusinkiewicz's rot_coord_sys).
Vec3 rotateInto(const Vec3& v, const Vec3& from, const Vec3& to) {
  const double c = from.dot(to);
  if (c <= -1.0 + 1e-12) return -v;  // flipped: a half turn about an axis in the plane
  const Vec3 w = from.cross(to);
  const Vec3 wv = w.cross(v);
  return v + wv + w.cross(wv) / (1.0 + c);
}

}  // namespace

std::vector<Vec3> vertexNormals(const TriangleMesh& mesh) {
  std::vector<Vec3> normals(mesh.numVertices(), Vec3::Zero());
  for (const auto& t : mesh.triangles) {
    const Vec3& p0 = mesh.positions[t[0]];
    const Vec3& p1 = mesh.positions[t[1]];
    const Vec3& p2 = mesh.positions[t[2]];
    const Vec3 n = (p1 - p0).cross(p2 - p0);
    if (!(n.squaredNorm() > 0.0)) continue;
    // Max's weights (sin / (|a| |b|)): exact on spheres, the best input for the tensor fit.
    const Vec3* p[3] = {&p0, &p1, &p2};
    for (int c = 0; c < 3; ++c) {
      const Vec3 a = *p[(c + 1) % 3] - *p[c], b = *p[(c + 2) % 3] - *p[c];
      const double l2 = a.squaredNorm() * b.squaredNorm();
      if (l2 > 0.0) normals[t[c]] += n / l2;
    }
  }
  for (Vec3& n : normals) {
    const double len = n.norm();
    n = len > 0.0 ? Vec3(n / len) : Vec3(Vec3::UnitZ());
  }
  return normals;
}

PrincipalCurvature computeCurvature(const TriangleMesh& mesh, const Topology& topology,
                                    const CurvatureOptions& options) {
  const int nv = mesh.numVertices();
  const int nf = mesh.numFaces();
  if (topology.numVertices() != nv || topology.numFaces() != nf)
    throw InvalidInputError("curvature: topology does not belong to the mesh");
  if (options.smoothing_iterations < 0)
    throw InvalidInputError("curvature: smoothing_iterations must be >= 0");

  PrincipalCurvature out;
  out.normals = vertexNormals(mesh);
  // Per-vertex tangent frame (pu, pv = n × pu) in which the tensor is accumulated.
  std::vector<Vec3> pu(nv);
  for (int v = 0; v < nv; ++v) pu[v] = out.normals[v].unitOrthogonal();
  // Tensor entries (e, f, g): II = [e f; f g] in (pu, pv), times the weight sum.
  std::vector<Eigen::Vector3d> tensor(nv, Eigen::Vector3d::Zero());
  out.areas.assign(nv, 0.0);

  for (int f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    const Vec3 e[3] = {mesh.positions[t[2]] - mesh.positions[t[1]],
                       mesh.positions[t[0]] - mesh.positions[t[2]],
                       mesh.positions[t[1]] - mesh.positions[t[0]]};
    const Vec3 cross = e[0].cross(e[1]);
    const double area = 0.5 * cross.norm();
    if (degenerate(e, area)) continue;
    const Vec3 nf = cross.normalized();
    const Vec3 u = e[0].normalized();
    const Vec3 w = nf.cross(u);
    // Least squares for II from the normal change along each edge:
    // II · (e·u, e·w) = (Δn·u, Δn·w), six equations in three unknowns.
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const Vec3 dn = out.normals[t[(i + 2) % 3]] - out.normals[t[(i + 1) % 3]];
      const double eu = e[i].dot(u), ew = e[i].dot(w);
      const double nu = dn.dot(u), nw = dn.dot(w);
      const Eigen::Vector3d r1(eu, ew, 0.0), r2(0.0, eu, ew);
      ata += r1 * r1.transpose() + r2 * r2.transpose();
      atb += r1 * nu + r2 * nw;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::Vector3d sf = ldlt.solve(atb);
    if (!sf.allFinite()) continue;
    double corner[3];
    cornerAreas(e, area, corner);
    for (int c = 0; c < 3; ++c) {
      const int v = t[c];
      const double weight = corner[c];
      if (!(weight > 0.0)) continue;
      // The vertex frame rotated into the face plane, in face coordinates.
      const Vec3& n = out.normals[v];
      const Vec3 ru = rotateInto(pu[v], n, nf);
      const Vec3 rv = rotateInto(n.cross(pu[v]), n, nf);
      const double u1 = ru.dot(u), v1 = ru.dot(w), u2 = rv.dot(u), v2 = rv.dot(w);
      tensor[v] +=
          weight * Eigen::Vector3d(sf[0] * u1 * u1 + 2 * sf[1] * u1 * v1 + sf[2] * v1 * v1,
                                   sf[0] * u1 * u2 + sf[1] * (u1 * v2 + u2 * v1) + sf[2] * v1 * v2,
                                   sf[0] * u2 * u2 + 2 * sf[1] * u2 * v2 + sf[2] * v2 * v2);
      out.areas[v] += weight;
    }
  }
  for (int v = 0; v < nv; ++v)
    if (out.areas[v] > 0.0) tensor[v] /= out.areas[v];

  // Optional 1-ring smoothing: neighbours' tensors rotated into v's frame, area weighted.
  for (int it = 0; it < options.smoothing_iterations; ++it) {
    std::vector<Eigen::Vector3d> smoothed(nv, Eigen::Vector3d::Zero());
    std::vector<double> weights(nv, 0.0);
    auto add = [&](int v, int j) {
      const Vec3& n = out.normals[v];
      const Vec3 ju = pu[j], jv = out.normals[j].cross(pu[j]);
      const Vec3 ru = rotateInto(pu[v], n, out.normals[j]);
      const Vec3 rv = rotateInto(n.cross(pu[v]), n, out.normals[j]);
      const double u1 = ru.dot(ju), v1 = ru.dot(jv), u2 = rv.dot(ju), v2 = rv.dot(jv);
      const Eigen::Vector3d& s = tensor[j];
      smoothed[v] += out.areas[j] *
                     Eigen::Vector3d(s[0] * u1 * u1 + 2 * s[1] * u1 * v1 + s[2] * v1 * v1,
                                     s[0] * u1 * u2 + s[1] * (u1 * v2 + u2 * v1) + s[2] * v1 * v2,
                                     s[0] * u2 * u2 + 2 * s[1] * u2 * v2 + s[2] * v2 * v2);
      weights[v] += out.areas[j];
    };
    for (int e = 0; e < topology.numEdges(); ++e) {
      const int h = topology.edgeHalfedge(e);
      add(topology.from(h), topology.to(h));
      add(topology.to(h), topology.from(h));
    }
    for (int v = 0; v < nv; ++v) {
      add(v, v);
      if (weights[v] > 0.0) smoothed[v] /= weights[v];
    }
    tensor.swap(smoothed);
  }

  out.k1.resize(nv);
  out.k2.resize(nv);
  out.d1.resize(nv);
  out.d2.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const Vec3& n = out.normals[v];
    const Vec3 pv = n.cross(pu[v]);
    const double a = tensor[v][0], b = tensor[v][1], c = tensor[v][2];
    // Eigen-decomposition of the symmetric 2×2 [a b; b c].
    const double mean = 0.5 * (a + c);
    const double radius = std::hypot(0.5 * (a - c), b);
    out.k1[v] = mean + radius;
    out.k2[v] = mean - radius;
    const double angle = 0.5 * std::atan2(2.0 * b, a - c);  // direction of the larger eigenvalue
    out.d1[v] = std::cos(angle) * pu[v] + std::sin(angle) * pv;
    out.d2[v] = n.cross(out.d1[v]);
  }
  return out;
}

}  // namespace aq
