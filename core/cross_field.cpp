#include "cross_field.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "errors.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2;
// Cotangent weights are clamped to this range (obtuse and needle triangles).
constexpr double kMinWeight = 1e-3;
constexpr double kMaxWeight = 1e4;
// Relative diagonal shift that keeps the system definite.
constexpr double kShift = 1e-10;
// A component whose total alignment pull is below this is treated as free.
constexpr double kFreeComponent = 1e-12;

// Wraps an angle into (−π, π].
double wrapAngle(double a) {
  a = std::remainder(a, 2 * kPi);
  if (a <= -kPi) a += 2 * kPi;
  return a;
}

// Unit tangent reference vector of each vertex: d1 when it is usable.
Vec3 tangentBasis(const Vec3& d, const Vec3& n) {
  const Vec3 t = d - n * n.dot(d);
  const double len = t.norm();
  return len > 1e-9 ? Vec3(t / len) : Vec3(n.unitOrthogonal());
}

// Angle at the tangent plane of normal n_to from `reference` to `v` (both tangent there).
double angleFrom(const Vec3& reference, const Vec3& v, const Vec3& n_to) {
  return std::atan2(v.dot(n_to.cross(reference)), v.dot(reference));
}

}  // namespace

Vec3 transportVector(const Vec3& v, const Vec3& n_from, const Vec3& n_to) {
  const Vec3 t = v - n_from * n_from.dot(v);
  const double c = n_from.dot(n_to);
  if (c > -1.0 + 1e-12) {
    // Rodrigues with w = n_from × n_to: R = I + [w]× + [w]×² / (1 + c).
    const Vec3 w = n_from.cross(n_to);
    const Vec3 wt = w.cross(t);
    return t + wt + w.cross(wt) / (1.0 + c);
  }
  // Opposite normals: a half turn about any axis a ⟂ n_from maps n_from to −n_from.
  Vec3 a = n_from.unitOrthogonal();
  return 2.0 * a * a.dot(t) - t;
}

void computeMatchingsAndSingularities(const TriangleMesh& mesh, const Topology& topology,
                                      CrossField* field) {
  const int nv = mesh.numVertices();
  if (topology.numVertices() != nv || topology.numFaces() != mesh.numFaces())
    throw InvalidInputError("cross field: topology does not belong to the mesh");
  if (static_cast<int>(field->normals.size()) != nv ||
      static_cast<int>(field->directions.size()) != nv)
    throw InvalidInputError("cross field: normals/directions must have one entry per vertex (" +
                            std::to_string(nv) + ")");
  const int nh = topology.numHalfedges();
  // ρ per halfedge i→j: angle at j from directions[j] to directions[i] transported to j.
  std::vector<double> rho(nh, 0.0);
  std::vector<int> k(nh, 0);
  field->matching.assign(nh, 0);
  for (int e = 0; e < topology.numEdges(); ++e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    const Vec3& nj = field->normals[j];
    const Vec3 t = transportVector(field->directions[i], field->normals[i], nj);
    const Vec3& dj = field->directions[j];
    const double r = std::atan2(t.dot(nj.cross(dj)), t.dot(dj));
    const int kr = static_cast<int>(std::lround(r / kHalfPi));  // in {−2..2}
    rho[h] = r;
    k[h] = kr;
    field->matching[h] = ((kr % 4) + 4) % 4;
    const int g = topology.twin(h);
    if (g >= 0) {  // the transport back is the inverse: exactly opposite angles
      rho[g] = -r;
      k[g] = -kr;
      field->matching[g] = ((-kr % 4) + 4) % 4;
    }
  }
  field->singularities.clear();
  for (int f = 0; f < topology.numFaces(); ++f) {
    double sum_rho = 0.0;
    int sum_k = 0;
    for (int c = 0; c < 3; ++c) {
      sum_rho += rho[3 * f + c];
      sum_k += k[3 * f + c];
    }
    const double holonomy = wrapAngle(sum_rho);
    const int m = static_cast<int>(std::lround((holonomy - sum_rho) / (2 * kPi)));
    const int q = sum_k + 4 * m;
    if (q != 0) field->singularities.push_back({f, q});
  }
}

CrossField computeCrossField(const TriangleMesh& mesh, const Topology& topology,
                             const PrincipalCurvature& curvature,
                             const CrossFieldOptions& options) {
  using Complex = std::complex<double>;
  const int nv = mesh.numVertices();
  if (topology.numVertices() != nv || topology.numFaces() != mesh.numFaces())
    throw InvalidInputError("cross field: topology does not belong to the mesh");
  const auto sized = [nv](const auto& a) { return static_cast<int>(a.size()) == nv; };
  if (!sized(curvature.normals) || !sized(curvature.d1) || !sized(curvature.k1) ||
      !sized(curvature.k2))
    throw InvalidInputError("cross field: curvature does not belong to the mesh");
  if (!(options.alignment_weight >= 0.0) || !std::isfinite(options.alignment_weight))
    throw InvalidInputError("cross field: alignment_weight must be finite and >= 0");

  CrossField field;
  field.normals = curvature.normals;
  std::vector<Vec3> basis(nv);
  for (int v = 0; v < nv; ++v) basis[v] = tangentBasis(curvature.d1[v], field.normals[v]);

  // Vertex areas: the curvature's mixed areas, or a third of the incident triangles.
  std::vector<double> area = curvature.areas;
  if (!sized(area)) {
    area.assign(nv, 0.0);
    for (const auto& t : mesh.triangles) {
      const double a = (mesh.positions[t[1]] - mesh.positions[t[0]])
                           .cross(mesh.positions[t[2]] - mesh.positions[t[0]])
                           .norm() /
                       6.0;
      for (int c = 0; c < 3; ++c) area[t[c]] += a;
    }
  }

  // Cotangent weight per edge (dimensionless, so the smoothness term is scale free). Clamped
  // positive so that the energy stays positive semi-definite on obtuse meshes.
  const int ne = topology.numEdges();
  std::vector<double> weight(ne, 0.0);
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const auto& t = mesh.triangles[f];
    for (int c = 0; c < 3; ++c) {
      // Halfedge 3f+c runs t[c] -> t[c+1]; the opposite corner is t[c+2].
      const Vec3& o = mesh.positions[t[(c + 2) % 3]];
      const Vec3 a = mesh.positions[t[c]] - o, b = mesh.positions[t[(c + 1) % 3]] - o;
      const double s = a.cross(b).norm();
      const double cot = s > 0.0 ? a.dot(b) / s : 0.0;
      weight[topology.edge(3 * f + c)] += 0.5 * cot;
    }
  }
  for (double& w : weight) w = std::clamp(w, kMinWeight, kMaxWeight);

  // Transport per edge in the 4th-power representation: z at i ↦ r z at j.
  std::vector<Complex> transport(ne);
  for (int e = 0; e < ne; ++e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    const Vec3 t = transportVector(basis[i], field.normals[i], field.normals[j]);
    transport[e] = std::polar(1.0, 4.0 * angleFrom(basis[j], t, field.normals[j]));
  }

  // Target crosses: the anisotropy density κ_v = (k1 − k2)² d1⁴ (d1 ↦ 1 in v's basis),
  // optionally averaged over 1-rings with the transport: incoherent (noise) directions cancel,
  // coherent ones survive. a_v = A_v |κ_v| is dimensionless (∫ (k1 − k2)² dA).
  std::vector<Complex> kappa(nv);
  for (int v = 0; v < nv; ++v) {
    const double aniso = curvature.k1[v] - curvature.k2[v];
    kappa[v] = std::isfinite(aniso) ? aniso * aniso : 0.0;
  }
  for (int it = 0; it < options.alignment_smoothing; ++it) {
    std::vector<Complex> sum(nv);
    std::vector<double> wsum(nv);
    for (int v = 0; v < nv; ++v) {
      sum[v] = area[v] * kappa[v];
      wsum[v] = area[v];
    }
    for (int e = 0; e < ne; ++e) {
      const int h = topology.edgeHalfedge(e);
      const int i = topology.from(h), j = topology.to(h);
      sum[j] += area[i] * transport[e] * kappa[i];
      sum[i] += area[j] * std::conj(transport[e]) * kappa[j];
      wsum[i] += area[j];
      wsum[j] += area[i];
    }
    for (int v = 0; v < nv; ++v) kappa[v] = wsum[v] > 0.0 ? sum[v] / wsum[v] : Complex(0.0);
  }
  field.alignment.resize(nv);
  std::vector<Complex> target(nv, 1.0);
  for (int v = 0; v < nv; ++v) {
    const double m = std::abs(kappa[v]);
    field.alignment[v] = std::min(area[v] * m, options.max_vertex_alignment);
    if (m > 0.0) target[v] = kappa[v] / m;
  }

  // Hermitian system K z = b of the energy Σ w |z_j − r_ij z_i|² + λ Σ a_v |z_v − q_v|², where
  // z_v = exp(4iθ_v) is the cross in v's basis and r_ij = exp(4iρ_ij) the transport.
  std::vector<Eigen::Triplet<Complex>> triplets;
  triplets.reserve(nv + 2 * static_cast<size_t>(ne));
  std::vector<double> diagonal(nv, 0.0);
  for (int e = 0; e < ne; ++e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    const double w = weight[e];
    diagonal[i] += w;
    diagonal[j] += w;
    triplets.emplace_back(j, i, -w * transport[e]);
    triplets.emplace_back(i, j, -w * std::conj(transport[e]));
  }
  Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(nv);
  for (int v = 0; v < nv; ++v) {
    const double a = options.alignment_weight * field.alignment[v];
    // A relative shift keeps components without any alignment (or isolated vertices) regular.
    triplets.emplace_back(v, v, diagonal[v] * (1.0 + kShift) + a + kShift);
    rhs[v] = a * target[v];
  }
  Eigen::SparseMatrix<Complex> K(nv, nv);
  K.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<Complex>> solver(K);
  if (solver.info() != Eigen::Success)
    throw InvalidInputError("cross field: factorization failed (degenerate mesh?)");
  Eigen::VectorXcd z = solver.solve(rhs);

  // Components with no alignment at all: the globally smoothest field, the smallest
  // eigenvector of the connection Laplacian, by inverse iteration on the same factorization.
  std::vector<int> component(nv, -1);
  for (int f = 0; f < mesh.numFaces(); ++f)
    for (int c = 0; c < 3; ++c) component[mesh.triangles[f][c]] = topology.faceComponent()[f];
  const int nc = topology.numComponents();
  std::vector<double> pull(nc, 0.0);
  for (int v = 0; v < nv; ++v)
    if (component[v] >= 0) pull[component[v]] += std::abs(rhs[v]);
  std::vector<char> free(nc, 0);
  bool any_free = false;
  for (int c = 0; c < nc; ++c) any_free |= (free[c] = pull[c] <= kFreeComponent);
  if (any_free) {
    Eigen::VectorXcd x = Eigen::VectorXcd::Zero(nv);
    for (int v = 0; v < nv; ++v)
      if (component[v] >= 0 && free[component[v]]) x[v] = 1.0;
    for (int it = 0; it < options.eigen_iterations; ++it) {
      Eigen::VectorXcd y =
          solver.solve((x.array() * Eigen::Map<Eigen::ArrayXd>(area.data(), nv)).matrix());
      for (int v = 0; v < nv; ++v)
        if (component[v] < 0 || !free[component[v]]) y[v] = 0.0;
      const double norm = y.norm();
      if (!(norm > 0.0)) break;
      x = y / norm;
    }
    for (int v = 0; v < nv; ++v)
      if (component[v] >= 0 && free[component[v]]) z[v] = x[v];
  }

  field.directions.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const double theta = std::isfinite(std::arg(z[v])) ? std::arg(z[v]) / 4.0 : 0.0;
    const Vec3& n = field.normals[v];
    field.directions[v] = std::cos(theta) * basis[v] + std::sin(theta) * n.cross(basis[v]);
  }
  computeMatchingsAndSingularities(mesh, topology, &field);
  return field;
}

int singularityIndexSumQuarters(const CrossField& field) {
  int sum = 0;
  for (const FieldSingularity& s : field.singularities) sum += s.index_quarters;
  return sum;
}

}  // namespace aq
