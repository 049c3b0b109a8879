#include "cross_field.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "dipoles.h"
#include "errors.h"
#include "parallel.h"
#include "pcg.h"

namespace aq {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2;
// Cotangent weights are clamped to this range (obtuse and needle triangles).
constexpr double kMinWeight = 1e-3;
constexpr double kMaxWeight = 1e2;
// Relative diagonal shift that keeps the system definite.
constexpr double kShift = 1e-10;
// A component whose total alignment pull λ Σ a_v (dimensionless) is below this is
// treated as free: a sphere stored in single precision has ~1e-9 of pure noise.
constexpr double kFreeComponent = 1e-6;
// Weight of a fixed direction against its smoothness row (creases).
constexpr double kFixedWeight = 1e3;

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

using Complex = std::complex<double>;
using SparseMatrix = Eigen::SparseMatrix<Complex>;  // column-major, Hermitian

// conj(a)·b and a·b as std::complex forms them for finite operands, without
// the branch to __muldc3's NaN recovery that keeps the solver's loops scalar.
inline Complex conjTimes(const Complex& a, const Complex& b) {
  return {a.real() * b.real() + a.imag() * b.imag(), a.real() * b.imag() - a.imag() * b.real()};
}
inline Complex times(const Complex& a, const Complex& b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

// Solver of a Hermitian positive definite system: a direct sparse LDLT for
// small systems; for large ones conjugate gradients preconditioned by one
// W-cycle of aggregation multigrid (symmetric Gauss–Seidel smoothing, Galerkin
// coarse operators, LDLT on the coarsest level). A surface LDLT fills in as
// n^1.5 and needs minutes for a million triangles; this needs about a second.
class HermitianSolver {
 public:
  bool compute(SparseMatrix a, int direct_max) {
    levels_.clear();
    const bool direct = a.rows() <= direct_max;
    levels_.emplace_back();
    levels_.back().a = std::move(a);
    while (!direct && levels_.back().a.rows() > kCoarsest) {
      Level& fine = levels_.back();
      const int coarse_size = aggregate(fine);
      if (coarse_size * 10 > fine.a.rows() * 9) break;  // no longer coarsening
      // Galerkin operator Pᴴ A P of the piecewise-constant (phase-carrying) prolongation.
      std::vector<Eigen::Triplet<Complex>> t;
      t.reserve(fine.a.nonZeros());
      for (int j = 0; j < fine.a.outerSize(); ++j)
        for (SparseMatrix::InnerIterator it(fine.a, j); it; ++it) {
          const int i = static_cast<int>(it.row());
          t.emplace_back(fine.agg[i], fine.agg[j],
                         times(conjTimes(fine.phase[i], it.value()), fine.phase[j]));
        }
      Level coarse;
      coarse.a.resize(coarse_size, coarse_size);
      coarse.a.setFromTriplets(t.begin(), t.end());
      levels_.push_back(std::move(coarse));
    }
    for (Level& level : levels_) {
      level.x.resize(level.a.rows());
      level.b.resize(level.a.rows());
    }
    direct_.compute(levels_.back().a);
    return direct_.info() == Eigen::Success;
  }

  /// Approximate smallest eigenvector of A x = μ M x (M = diag(mass)) over the unknowns
  /// with mask set (others 0): inverse iteration on the coarsest level, then down the
  /// hierarchy prolongation plus Gauss–Seidel sweeps on (A − μM) x = 0 (cascadic), then
  /// `refinements` inexact inverse iterations on the finest level.
  Eigen::VectorXcd smallestEigenvector(const std::vector<double>& mass,
                                       const std::vector<char>& mask, int iterations,
                                       int refinements) {
    const size_t nl = levels_.size();
    std::vector<Eigen::VectorXd> m(nl);
    std::vector<std::vector<char>> on(nl);
    m[0] = Eigen::Map<const Eigen::VectorXd>(mass.data(), mass.size());
    on[0] = mask;
    for (size_t l = 0; l + 1 < nl; ++l) {
      m[l + 1] = Eigen::VectorXd::Zero(levels_[l + 1].a.rows());
      on[l + 1].assign(levels_[l + 1].a.rows(), 0);
      for (size_t i = 0; i < levels_[l].agg.size(); ++i) {
        m[l + 1][levels_[l].agg[i]] += m[l][i];
        on[l + 1][levels_[l].agg[i]] |= on[l][i];
      }
    }
    auto masked = [&](size_t l, Eigen::VectorXcd& x) {
      for (Eigen::Index i = 0; i < x.size(); ++i)
        if (!on[l][i]) x[i] = 0.0;
    };
    Eigen::VectorXcd x = Eigen::VectorXcd::Ones(levels_.back().a.rows());
    masked(nl - 1, x);
    for (int it = 0; it < iterations; ++it) {
      Eigen::VectorXcd y = direct_.solve((x.array() * m[nl - 1].array()).matrix());
      masked(nl - 1, y);
      const double norm = y.norm();
      if (!(norm > 0.0)) break;
      x = y / norm;
    }
    for (size_t l = nl - 1; l-- > 0;) {
      const Level& level = levels_[l];
      Eigen::VectorXcd fine(level.a.rows());
      for (Eigen::Index i = 0; i < fine.size(); ++i) fine[i] = level.phase[i] * x[level.agg[i]];
      x = std::move(fine);
      for (int sweep = 0; sweep < kCascadicSweeps; ++sweep) {
        Eigen::VectorXcd ax(x.size());
        multiply(level.a, x, ax);
        const double mu = x.dot(ax).real() / (x.array().abs2() * m[l].array()).sum();
        shiftedGaussSeidel(level.a, m[l], mu, x, sweep % 2 == 0);
        masked(l, x);
      }
      x.normalize();
    }
    if (nl == 1) return x;
    Eigen::VectorXcd guess;
    for (int it = 0; it < refinements; ++it) {
      Eigen::VectorXcd y = solve((x.array() * m[0].array()).matrix(), guess, kEigenTolerance);
      masked(0, y);
      const double norm = y.norm();
      if (!(norm > 0.0)) break;
      guess = y / x.norm();  // A⁻¹M grows a converged iterate by norm / |x|
      x = y / norm;
    }
    return x;
  }

  Eigen::VectorXcd solve(const Eigen::VectorXcd& b, const Eigen::VectorXcd& guess,
                         double tolerance = kTolerance) {
    if (levels_.size() == 1) return direct_.solve(b);
    // The preconditioner is Hermitian (forward Gauss–Seidel before the coarse
    // correction, backward after).
    return preconditionedConjugateGradient(
        b, guess, tolerance, kMaxIterations,
        [this](const Eigen::VectorXcd& x, Eigen::VectorXcd& y) { multiply(levels_[0].a, x, y); },
        [this](const Eigen::VectorXcd& r) {
          levels_[0].b = r;
          vcycle(0);
          return levels_[0].x;
        });
  }

 private:
  static constexpr int kCoarsest = 2000;  // unknowns solved directly in the multigrid
  static constexpr int kMaxIterations = 500;
  static constexpr double kTolerance = 1e-6;       // relative residual: directions to ~1e-5 rad
  static constexpr double kEigenTolerance = 1e-3;  // inexact solves in inverse iteration
  static constexpr int kCascadicSweeps = 4;
  // Piecewise-constant prolongation underestimates smooth errors; scaling the coarse
  // correction compensates (keeps the preconditioner Hermitian).
  static constexpr double kOverCorrection = 1.5;

  struct Level {
    SparseMatrix a;
    std::vector<int> agg;        // coarse unknown of each unknown
    std::vector<Complex> phase;  // z ≈ phase · z_coarse
    Eigen::VectorXcd x, b;       // work vectors of the V-cycle
  };

  // y = A x, reading row i of the Hermitian A as the conjugate of column i.
  static void multiply(const SparseMatrix& a, const Eigen::VectorXcd& x, Eigen::VectorXcd& y) {
    for (int i = 0; i < a.outerSize(); ++i) {
      Complex sum = 0.0;
      for (SparseMatrix::InnerIterator it(a, i); it; ++it)
        sum += conjTimes(it.value(), x[it.row()]);
      y[i] = sum;
    }
  }

  // Aggregates of a vertex with its free neighbours; the rest joins the most strongly
  // connected neighbouring aggregate. The phase of each unknown is the transport from its
  // aggregate's root (A_ji = −w r with z_j ≈ r z_i). Returns the number of aggregates.
  static int aggregate(Level& level) {
    const SparseMatrix& a = level.a;
    const int n = static_cast<int>(a.rows());
    std::vector<int>& agg = level.agg;
    std::vector<Complex>& phase = level.phase;
    agg.assign(n, -1);
    phase.assign(n, 1.0);
    int count = 0;
    for (int i = 0; i < n; ++i) {
      if (agg[i] >= 0) continue;
      bool free = true;
      for (SparseMatrix::InnerIterator it(a, i); it && free; ++it)
        free = it.row() == i || agg[it.row()] < 0;
      if (!free) continue;
      agg[i] = count;
      for (SparseMatrix::InnerIterator it(a, i); it; ++it) {
        const int j = static_cast<int>(it.row());
        if (j == i || std::abs(it.value()) == 0.0) continue;
        agg[j] = count;
        phase[j] = -it.value() / std::abs(it.value());
      }
      ++count;
    }
    for (int i = 0; i < n; ++i) {
      if (agg[i] >= 0) continue;
      int best = -1;
      double strength = 0.0;
      Complex r = 1.0;
      for (SparseMatrix::InnerIterator it(a, i); it; ++it) {
        const int k = static_cast<int>(it.row());
        // Column i holds A(k, i) = conj(A(i, k)); z_i ≈ r z_k with A(i, k) = −w r.
        if (k == i || agg[k] < 0 || std::abs(it.value()) <= strength) continue;
        best = k;
        strength = std::abs(it.value());
        r = -std::conj(it.value()) / strength;
      }
      if (best < 0) {
        agg[i] = count++;
      } else {
        agg[i] = agg[best];
        phase[i] = r * phase[best];
      }
    }
    return count;
  }

  // One Gauss–Seidel sweep on A x = b.
  static void gaussSeidel(const SparseMatrix& a, const Eigen::VectorXcd& b, Eigen::VectorXcd& x,
                          bool forward) {
    const int n = static_cast<int>(a.rows());
    for (int k = 0; k < n; ++k) {
      const int i = forward ? k : n - 1 - k;
      Complex sum = b[i];
      double diag = 1.0;
      for (SparseMatrix::InnerIterator it(a, i); it; ++it) {
        if (it.row() == i)
          diag = it.value().real();
        else
          sum -= conjTimes(it.value(), x[it.row()]);
      }
      x[i] = sum / diag;
    }
  }

  // One Gauss–Seidel sweep on (A − μ diag(m)) x = 0.
  static void shiftedGaussSeidel(const SparseMatrix& a, const Eigen::VectorXd& m, double mu,
                                 Eigen::VectorXcd& x, bool forward) {
    const int n = static_cast<int>(a.rows());
    for (int k = 0; k < n; ++k) {
      const int i = forward ? k : n - 1 - k;
      Complex sum = 0.0;
      double diag = 1.0;
      for (SparseMatrix::InnerIterator it(a, i); it; ++it) {
        if (it.row() == i)
          diag = it.value().real() - mu * m[i];
        else
          sum -= conjTimes(it.value(), x[it.row()]);
      }
      if (diag > 0.0) x[i] = sum / diag;
    }
  }

  // levels_[l].x ≈ A_l⁻¹ levels_[l].b (one W-cycle).
  void vcycle(size_t l) {
    Level& level = levels_[l];
    if (l + 1 == levels_.size()) {
      level.x = direct_.solve(level.b);
      return;
    }
    Level& coarse = levels_[l + 1];
    level.x.setZero();
    gaussSeidel(level.a, level.b, level.x, true);
    coarse.b.setZero();
    for (int i = 0; i < level.a.outerSize(); ++i) {
      Complex r = level.b[i];
      for (SparseMatrix::InnerIterator it(level.a, i); it; ++it)
        r -= conjTimes(it.value(), level.x[it.row()]);
      coarse.b[level.agg[i]] += conjTimes(level.phase[i], r);
    }
    vcycle(l + 1);
    if (l + 2 < levels_.size()) {
      // W-cycle: a second coarse correction on the coarse residual (cheap: the coarse
      // levels are ~8× smaller; unsmoothed aggregation needs it to converge well).
      const Eigen::VectorXcd first = coarse.x, b = coarse.b;
      Eigen::VectorXcd ax(first.size());
      multiply(coarse.a, first, ax);
      coarse.b = b - ax;
      vcycle(l + 1);
      coarse.x += first;
      coarse.b = b;
    }
    for (int i = 0; i < level.a.outerSize(); ++i)
      level.x[i] += times(kOverCorrection * level.phase[i], coarse.x[level.agg[i]]);
    gaussSeidel(level.a, level.b, level.x, false);
  }

  std::vector<Level> levels_;
  Eigen::SimplicialLDLT<SparseMatrix> direct_;
};

// The transport's holonomy around face f: the signed area of the spherical
// triangle of its vertex normals (parallel transport on the Gauss sphere along
// great-circle arcs), Van Oosterom–Strackee; unlike wrapping Σρ into (−π, π] this
// also holds on coarse meshes, where one face's normals span more than π.
double faceHolonomy(const TriangleMesh& mesh, int f, const std::vector<Vec3>& normals) {
  const auto& t = mesh.triangles[f];
  const Vec3& na = normals[t[0]];
  const Vec3& nb = normals[t[1]];
  const Vec3& nc = normals[t[2]];
  double holonomy =
      2.0 * std::atan2(na.dot(nb.cross(nc)), 1.0 + na.dot(nb) + nb.dot(nc) + nc.dot(na));
  // That is the smaller of the two regions the arcs bound. On very coarse meshes (a
  // tetrahedron) the face's Gauss image is the larger one: the normals span a wide
  // triangle and the face normal lies opposite their centroid. Its signed area differs
  // by 4π. (A folded sliver also has its normal opposite, but its normals nearly agree.)
  const Vec3 face_normal = (mesh.positions[t[1]] - mesh.positions[t[0]])
                               .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
  if (std::abs(holonomy) > kHalfPi && face_normal.dot(na + nb + nc) < 0.0)
    holonomy += holonomy < 0.0 ? 4 * kPi : -4 * kPi;
  return holonomy;
}

// faceHolonomy of every face.
std::vector<double> faceHolonomies(const TriangleMesh& mesh, const std::vector<Vec3>& normals) {
  std::vector<double> holonomy(mesh.numFaces());
  parallelFor(0, mesh.numFaces(), [&](int f) { holonomy[f] = faceHolonomy(mesh, f, normals); });
  return holonomy;
}

// The vertices of the parts with noise finer than their edges: a face whose
// vertex normals span more than a quarter turn beside one that turns the
// other way (a scan's normals point anywhere). A sharp corner of a coarse
// part turns one way only; the smooth and CAD meshes here have none, the
// 50-part truck a few. The whole part, so that no seam between two kinds of
// normals runs through it.
// `holonomy`: faceHolonomies of the true normals.
std::vector<char> verticesOfNoisyParts(const TriangleMesh& mesh, const Topology& topology,
                                       const std::vector<double>& holonomy) {
  const int nv = mesh.numVertices();
  const int nf = mesh.numFaces();
  std::vector<char> positive(nv, 0), negative(nv, 0);
  for (int f = 0; f < nf; ++f) {
    for (int v : mesh.triangles[f]) {
      if (holonomy[f] > kHalfPi) positive[v] = 1;
      if (holonomy[f] < -kHalfPi) negative[v] = 1;
    }
  }
  const std::vector<int>& component = topology.faceComponent();
  std::vector<char> noisy_part(topology.numComponents(), 0);
  for (int f = 0; f < nf; ++f) {
    if (!(std::abs(holonomy[f]) > kHalfPi)) continue;
    for (int v : mesh.triangles[f])
      if (holonomy[f] > 0 ? negative[v] : positive[v]) noisy_part[component[f]] = 1;
  }
  std::vector<char> noisy(nv, 0);
  for (int f = 0; f < nf; ++f)
    if (noisy_part[component[f]])
      for (int v : mesh.triangles[f]) noisy[v] = 1;
  return noisy;
}

// The normals of noisy vertices from the surface's vector area about them:
// the area-weighted face normals, summed and spread by `passes` rounds of
// 1-ring averaging. A sum of face normals depends only on the patch's rim,
// so folds inside cancel where averaging unit normals keeps them.
void normalsFromVectorArea(const TriangleMesh& mesh, const Topology& topology, int passes,
                           const std::vector<char>& noisy, std::vector<Vec3>* normals) {
  const int nv = mesh.numVertices();
  std::vector<Vec3> area(nv, Vec3::Zero()), sum(nv);
  for (const auto& t : mesh.triangles) {
    const Vec3 a = (mesh.positions[t[1]] - mesh.positions[t[0]])
                       .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
    for (int v : t) area[v] += a;
  }
  std::vector<int> degree(nv, 1);
  for (int e = 0; e < topology.numEdges(); ++e) {
    const int h = topology.edgeHalfedge(e);
    ++degree[topology.from(h)];
    ++degree[topology.to(h)];
  }
  for (int it = 0; it < passes; ++it) {
    sum = area;
    for (int e = 0; e < topology.numEdges(); ++e) {
      const int h = topology.edgeHalfedge(e);
      const int i = topology.from(h), j = topology.to(h);
      sum[i] += area[j];
      sum[j] += area[i];
    }
    for (int v = 0; v < nv; ++v) area[v] = sum[v] / degree[v];
  }
  for (int v = 0; v < nv; ++v)
    if (noisy[v] && area[v].norm() > 0.0) (*normals)[v] = area[v].normalized();
}

// `passes` rounds of area-weighted 1-ring averaging of unit normals (only
// neighbours on the same side: a thin plate's two faces do not cancel), each
// kept within the angle of cosine `min_cosine` of its own true normal, so the
// field's tangent planes follow the surface at the averaging scale while the
// Gauss map keeps its degree (the singularity indices still sum to χ).
void averageTangentPlanes(const Topology& topology, const std::vector<double>& area, int passes,
                          double min_cosine, std::vector<Vec3>* normals) {
  const int nv = static_cast<int>(normals->size());
  const std::vector<Vec3> truth = *normals;
  std::vector<Vec3> sum(nv);
  for (int it = 0; it < passes; ++it) {
    for (int v = 0; v < nv; ++v) sum[v] = area[v] * (*normals)[v];
    for (int e = 0; e < topology.numEdges(); ++e) {
      const int h = topology.edgeHalfedge(e);
      const int i = topology.from(h), j = topology.to(h);
      if ((*normals)[i].dot((*normals)[j]) <= 0.0) continue;
      sum[i] += area[j] * (*normals)[j];
      sum[j] += area[i] * (*normals)[i];
    }
    for (int v = 0; v < nv; ++v) {
      const double len = sum[v].norm();
      if (!(len > 0.0)) continue;
      Vec3 n = sum[v] / len;
      const Vec3& n0 = truth[v];
      const double c = n.dot(n0);
      if (c < min_cosine) {
        // Back towards the true normal, onto the cone of the bound.
        const Vec3 t = n - c * n0;
        const double t_len = t.norm();
        n = t_len > 1e-12
                ? Vec3(min_cosine * n0 + std::sqrt(1.0 - min_cosine * min_cosine) * t / t_len)
                : n0;
      }
      (*normals)[v] = n;
    }
  }
}

// Averaged normals are a deformation of the true ones; the singularity
// indices sum to the degree of the Gauss map only while no face's spherical
// triangle jumps on the way (a coarse or thin part: a tetrahedron's corners,
// the two sides of a plate thinner than the averaging). Faces whose
// holonomy changed by more than π/2 get their vertices' true normals back,
// until none does. On a closed component the total is 2π times its Euler
// characteristic whatever the normals, so a total that still moved means a
// jump spread over several faces: that component gets its true normals. A
// component with a boundary has no such invariant (the boundary's turning
// takes up the difference: the extruder cover's total moved by 4 rad on a
// fine working mesh, and resetting the whole mesh for it undid the
// averaging there, 190 singularities instead of 130). `true_holonomy`:
// faceHolonomies of `truth`.
void keepGaussMapDegree(const TriangleMesh& mesh, const Topology& topology,
                        const std::vector<Vec3>& truth, const std::vector<double>& true_holonomy,
                        std::vector<Vec3>* normals) {
  const int nf = mesh.numFaces();
  for (int round = 0; round < 8; ++round) {
    bool changed = false;
    for (int f = 0; f < nf; ++f) {
      if (std::abs(faceHolonomy(mesh, f, *normals) - true_holonomy[f]) <= kHalfPi) continue;
      for (int v : mesh.triangles[f])
        if ((*normals)[v] != truth[v]) {
          (*normals)[v] = truth[v];
          changed = true;
        }
    }
    if (!changed) break;
  }
  const int nc = topology.numComponents();
  const std::vector<int>& component = topology.faceComponent();
  std::vector<double> moved(nc, 0.0);
  std::vector<char> closed(nc, 1);
  for (int f = 0; f < nf; ++f)
    moved[component[f]] += faceHolonomy(mesh, f, *normals) - true_holonomy[f];
  for (int e = 0; e < topology.numEdges(); ++e)
    if (topology.isBoundaryEdge(e)) closed[component[Topology::face(topology.edgeHalfedge(e))]] = 0;
  for (int f = 0; f < nf; ++f)
    if (closed[component[f]] && std::abs(moved[component[f]]) > kPi)
      for (int v : mesh.triangles[f]) (*normals)[v] = truth[v];
}

// `passes` rounds of area-weighted 1-ring averaging of a 4-direction density
// (moved along edges by the transport: z at i ↦ transport[e] z at j) and of
// a scalar beside it.
void averageOverRings(const Topology& topology, const std::vector<double>& area,
                      const std::vector<Complex>& transport, int passes,
                      std::vector<Complex>* density, std::vector<double>* scalar) {
  const int nv = static_cast<int>(area.size());
  const int ne = topology.numEdges();
  std::vector<Complex> sum(nv);
  std::vector<double> scalar_sum(nv), wsum(nv);
  for (int it = 0; it < passes; ++it) {
    for (int v = 0; v < nv; ++v) {
      sum[v] = area[v] * (*density)[v];
      scalar_sum[v] = area[v] * (*scalar)[v];
      wsum[v] = area[v];
    }
    for (int e = 0; e < ne; ++e) {
      const int h = topology.edgeHalfedge(e);
      const int i = topology.from(h), j = topology.to(h);
      sum[j] += area[i] * times(transport[e], (*density)[i]);
      sum[i] += area[j] * conjTimes(transport[e], (*density)[j]);
      scalar_sum[j] += area[i] * (*scalar)[i];
      scalar_sum[i] += area[j] * (*scalar)[j];
      wsum[i] += area[j];
      wsum[j] += area[i];
    }
    for (int v = 0; v < nv; ++v) {
      (*density)[v] = wsum[v] > 0.0 ? sum[v] / wsum[v] : Complex(0.0);
      (*scalar)[v] = wsum[v] > 0.0 ? scalar_sum[v] / wsum[v] : 0.0;
    }
  }
}

// Solves the block-diagonal system (one block per component; vertices of
// no component get 0) one component at a time: conjugate gradients share
// their step lengths over all the blocks, so the whole system converged at
// the pace of its worst-conditioned part (a 57-part assembly took 432
// iterations, one part takes about 20). A free component (no alignment)
// takes the smallest eigenvector of its own block; the others start their
// iterative solve from the targets (the answer where alignment dominates).
Eigen::VectorXcd solvePerComponent(const std::vector<Eigen::Triplet<Complex>>& triplets,
                                   const Eigen::VectorXcd& rhs, const std::vector<Complex>& target,
                                   const std::vector<int>& component, const std::vector<char>& free,
                                   const std::vector<double>& area,
                                   const CrossFieldOptions& options) {
  const int nv = static_cast<int>(component.size());
  const int nc = static_cast<int>(free.size());
  std::vector<int> local(nv, -1), size(nc, 0);
  for (int v = 0; v < nv; ++v)
    if (component[v] >= 0) local[v] = size[component[v]]++;
  std::vector<std::vector<int>> vertices(nc);
  for (int c = 0; c < nc; ++c) vertices[c].reserve(size[c]);
  for (int v = 0; v < nv; ++v)
    if (component[v] >= 0) vertices[component[v]].push_back(v);
  std::vector<std::vector<Eigen::Triplet<Complex>>> blocks(nc);
  for (const auto& t : triplets) {
    const int c = component[t.row()];
    if (c >= 0) blocks[c].emplace_back(local[t.row()], local[t.col()], t.value());
  }
  Eigen::VectorXcd z = Eigen::VectorXcd::Zero(nv);
  for (int c = 0; c < nc; ++c) {
    const int n = size[c];
    if (n == 0) continue;
    SparseMatrix block(n, n);
    block.setFromTriplets(blocks[c].begin(), blocks[c].end());
    std::vector<Eigen::Triplet<Complex>>().swap(blocks[c]);
    HermitianSolver solver;
    if (!solver.compute(std::move(block), options.direct_solver_max_vertices))
      throw InvalidInputError("cross field: factorization failed (degenerate mesh?)");
    const std::vector<int>& own = vertices[c];
    Eigen::VectorXcd x;
    if (free[c]) {
      std::vector<double> mass(n);
      for (int i = 0; i < n; ++i) mass[i] = area[own[i]];
      x = solver.smallestEigenvector(mass, std::vector<char>(n, 1), options.eigen_iterations,
                                     options.eigen_refinements);
    } else {
      Eigen::VectorXcd b(n), guess(n);
      for (int i = 0; i < n; ++i) {
        b[i] = rhs[own[i]];
        guess[i] = b[i] != 0.0 ? target[own[i]] : 0.0;
      }
      x = solver.solve(b, guess);
    }
    for (int i = 0; i < n; ++i) z[own[i]] = x[i];
  }
  return z;
}

// ρ of edge e's own halfedge i→j (Topology::edgeHalfedge): the angle at j
// from directions[j] to directions[i] transported to j; its twin's is −ρ.
double edgeTurn(const Topology& topology, const CrossField& field, int e) {
  const int h = topology.edgeHalfedge(e);
  const int i = topology.from(h), j = topology.to(h);
  const Vec3& nj = field.normals[j];
  const Vec3 t = transportVector(field.directions[i], field.normals[i], nj);
  const Vec3& dj = field.directions[j];
  return std::atan2(t.dot(nj.cross(dj)), t.dot(dj));
}

int matchingOf(double turn) {
  const int k = static_cast<int>(std::lround(turn / kHalfPi));
  return ((k % 4) + 4) % 4;
}

// Index in quarters of face f from the turns ρ of its three halfedges: Σk + 4m
// (computeMatchingsAndSingularities).
int faceIndexFromTurns(const TriangleMesh& mesh, const std::vector<Vec3>& normals, int f,
                       const double* rho) {
  double sum_rho = 0.0;
  int sum_k = 0;
  for (int c = 0; c < 3; ++c) {
    sum_rho += rho[c];
    sum_k += static_cast<int>(std::lround(rho[c] / kHalfPi));
  }
  const double holonomy = faceHolonomy(mesh, f, normals);
  const int m = static_cast<int>(std::lround((holonomy - sum_rho) / (2 * kPi)));
  return sum_k + 4 * m;
}

// The cross of z (the 4th power in v's basis) at v, or the fixed tangent.
void setDirection(const Complex& z, const Vec3& basis, bool fixed, const CrossFieldOptions& options,
                  int v, CrossField* field) {
  const double theta = std::isfinite(std::arg(z)) ? std::arg(z) / 4.0 : 0.0;
  const Vec3& n = field->normals[v];
  field->directions[v] = std::cos(theta) * basis + std::sin(theta) * n.cross(basis);
  if (fixed) {  // exactly the tangent
    const Vec3& t = (*options.fixed_directions)[v];
    field->directions[v] = (t - t.dot(n) * n).normalized();
  }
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
  field->matching.assign(nh, 0);
  // Every edge writes its two halfedges only.
  parallelFor(0, topology.numEdges(), [&](int e) {
    const int h = topology.edgeHalfedge(e);
    const double r = edgeTurn(topology, *field, e);
    rho[h] = r;
    field->matching[h] = matchingOf(r);
    const int g = topology.twin(h);
    if (g >= 0) {  // the transport back is the inverse: exactly opposite angles
      rho[g] = -r;
      field->matching[g] = matchingOf(-r);
    }
  });
  // Index (in quarters) of every face, then the singular ones in face order.
  std::vector<int> face_index(topology.numFaces(), 0);
  parallelFor(0, topology.numFaces(), [&](int f) {
    face_index[f] = faceIndexFromTurns(mesh, field->normals, f, &rho[3 * f]);
  });
  field->singularities.clear();
  for (int f = 0; f < topology.numFaces(); ++f)
    if (face_index[f] != 0) field->singularities.push_back({f, face_index[f]});
}

void updateMatchingsAndSingularities(const TriangleMesh& mesh, const Topology& topology,
                                     const std::vector<int>& vertices, CrossField* field) {
  std::vector<int> faces;
  for (int v : vertices)
    for (int h : topology.outgoing(v)) faces.push_back(Topology::face(h));
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  std::vector<FieldSingularity> kept;
  for (const FieldSingularity& s : field->singularities)
    if (!std::binary_search(faces.begin(), faces.end(), s.face)) kept.push_back(s);
  for (int f : faces) {
    double rho[3];
    for (int c = 0; c < 3; ++c) {
      const int h = 3 * f + c, e = topology.edge(h), g = topology.twin(h);
      const double turn = edgeTurn(topology, *field, e);
      const double own = topology.edgeHalfedge(e) == h ? turn : -turn;
      rho[c] = own;
      field->matching[h] = matchingOf(own);
      if (g >= 0) field->matching[g] = matchingOf(-own);
    }
    const int index = faceIndexFromTurns(mesh, field->normals, f, rho);
    if (index != 0) kept.push_back({f, index});
  }
  std::sort(kept.begin(), kept.end(),
            [](const FieldSingularity& a, const FieldSingularity& b) { return a.face < b.face; });
  field->singularities = std::move(kept);
}

CrossField computeCrossField(const TriangleMesh& mesh, const Topology& topology,
                             const PrincipalCurvature& curvature,
                             const CrossFieldOptions& options) {
  const int nv = mesh.numVertices();
  if (topology.numVertices() != nv || topology.numFaces() != mesh.numFaces())
    throw InvalidInputError("cross field: topology does not belong to the mesh");
  const auto sized = [nv](const auto& a) { return static_cast<int>(a.size()) == nv; };
  if (!sized(curvature.normals) || !sized(curvature.d1) || !sized(curvature.k1) ||
      !sized(curvature.k2))
    throw InvalidInputError("cross field: curvature does not belong to the mesh");
  if (!(options.alignment_weight >= 0.0) || !std::isfinite(options.alignment_weight))
    throw InvalidInputError("cross field: alignment_weight must be finite and >= 0");
  if (!(options.scale >= 0.0) || !(options.significant_turn >= 0.0) ||
      !(options.min_coherence >= 0.0) || !(options.full_coherence > options.min_coherence) ||
      !(options.normal_smoothing >= 0.0) || !(options.max_normal_deviation >= 0.0) ||
      options.eigen_iterations < 0 || options.eigen_refinements < 0)
    throw InvalidInputError("cross field: negative option or empty coherence ramp");

  const int ne = topology.numEdges();
  double mean_edge = 0.0;
  for (int e = 0; e < ne; ++e) {
    const int h = topology.edgeHalfedge(e);
    mean_edge += (mesh.positions[topology.from(h)] - mesh.positions[topology.to(h)]).norm();
  }
  mean_edge = ne > 0 ? mean_edge / ne : 0.0;
  const double scale = options.scale > 0.0 ? options.scale : 4.0 * mean_edge;
  // A pass of 1-ring averaging spreads by about one edge length (a random
  // walk: n passes reach √n edges); bounded for meshes much finer than ℓ.
  auto passesFor = [mean_edge](double radius) {
    return mean_edge > 0.0
               ? static_cast<int>(std::min(64.0, std::ceil(std::pow(radius / mean_edge, 2.0))))
               : 0;
  };

  CrossField field;
  field.normals = curvature.normals;
  std::vector<Vec3> basis(nv);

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

  if (options.normal_smoothing > 0.0) {
    // Where noise finer than the edges makes the vertex normals meaningless,
    // the true normals are the surface's over twice the field's scale.
    std::vector<Vec3> truth = curvature.normals;
    std::vector<double> true_holonomy = faceHolonomies(mesh, truth);
    const std::vector<char> noisy = verticesOfNoisyParts(mesh, topology, true_holonomy);
    if (std::find(noisy.begin(), noisy.end(), 1) != noisy.end()) {
      normalsFromVectorArea(mesh, topology, passesFor(2.0 * scale), noisy, &truth);
      field.normals = truth;
      true_holonomy = faceHolonomies(mesh, truth);
    }
    averageTangentPlanes(topology, area, passesFor(options.normal_smoothing * scale),
                         std::cos(options.max_normal_deviation), &field.normals);
    keepGaussMapDegree(mesh, topology, truth, true_holonomy, &field.normals);
  }
  for (int v = 0; v < nv; ++v) basis[v] = tangentBasis(curvature.d1[v], field.normals[v]);

  // Cotangent weight per edge (dimensionless, so the smoothness term is scale free). Clamped
  // positive so that the energy stays positive semi-definite on obtuse meshes.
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
  parallelFor(0, ne, [&](int e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    const Vec3 t = transportVector(basis[i], field.normals[i], field.normals[j]);
    transport[e] = std::polar(1.0, 4.0 * angleFrom(basis[j], t, field.normals[j]));
  });

  // Target crosses at the field's scale ℓ: the anisotropy density
  // κ_v = (k1 − k2)² d1⁴ (d1 ↦ 1 in v's basis) averaged with the transport
  // over about ℓ (incoherent noise cancels, coherent directions survive), and
  // beside it the average of |κ|, whose ratio is the coherence.
  std::vector<Complex> kappa(nv);
  std::vector<double> magnitude(nv);
  for (int v = 0; v < nv; ++v) {
    const double aniso = curvature.k1[v] - curvature.k2[v];
    magnitude[v] = std::isfinite(aniso) ? aniso * aniso : 0.0;
    kappa[v] = magnitude[v];
  }
  averageOverRings(topology, area, transport, passesFor(scale), &kappa, &magnitude);
  field.alignment.resize(nv);
  std::vector<Complex> target(nv, 1.0);
  const double ramp = options.full_coherence - options.min_coherence;
  const double tau2 = options.significant_turn * options.significant_turn;
  for (int v = 0; v < nv; ++v) {
    const double m = std::abs(kappa[v]);
    if (!(m > 0.0) || !(magnitude[v] > 0.0)) {
      field.alignment[v] = 0.0;
      continue;
    }
    target[v] = kappa[v] / m;
    const double coherence =
        std::clamp((m / magnitude[v] - options.min_coherence) / ramp, 0.0, 1.0);
    const double turn2 = scale * scale * magnitude[v];  // (ℓ |k1 − k2|)²
    const double significance = tau2 > 0.0 ? turn2 / (turn2 + tau2) : 1.0;
    field.alignment[v] = coherence * significance * area[v] / (scale * scale);
  }

  // Fixed directions: the target is the given tangent, with a weight that
  // dominates the smoothness term (the cross holds it to ~1e-4 rad).
  std::vector<char> fixed(nv, 0);
  if (options.fixed_directions) {
    if (!sized(*options.fixed_directions))
      throw InvalidInputError("cross field: fixed directions do not belong to the mesh");
    for (int v = 0; v < nv; ++v) {
      const Vec3& n = field.normals[v];
      Vec3 t = (*options.fixed_directions)[v];
      t -= t.dot(n) * n;
      if (!(t.norm() > 1e-12)) continue;
      const double angle = std::atan2(t.dot(n.cross(basis[v])), t.dot(basis[v]));
      target[v] = std::polar(1.0, 4.0 * angle);
      fixed[v] = 1;
    }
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
    const double a = fixed[v] ? kFixedWeight * (diagonal[v] + 1.0)
                              : options.alignment_weight * field.alignment[v];
    // A relative shift keeps components without any alignment (or isolated vertices) regular.
    triplets.emplace_back(v, v, diagonal[v] * (1.0 + kShift) + a + kShift);
    rhs[v] = a * target[v];
  }
  // Components with no alignment at all: the globally smoothest field, the smallest
  // eigenvector of their own block of the connection Laplacian (solvePerComponent).
  std::vector<int> component(nv, -1);
  for (int f = 0; f < mesh.numFaces(); ++f)
    for (int c = 0; c < 3; ++c) component[mesh.triangles[f][c]] = topology.faceComponent()[f];
  const int nc = topology.numComponents();
  std::vector<double> pull(nc, 0.0);
  for (int v = 0; v < nv; ++v)
    if (component[v] >= 0)
      pull[component[v]] += fixed[v] ? 1.0 : options.alignment_weight * field.alignment[v];
  std::vector<char> free(nc, 0);
  for (int c = 0; c < nc; ++c) free[c] = pull[c] <= kFreeComponent;
  const Eigen::VectorXcd z =
      solvePerComponent(triplets, rhs, target, component, free, area, options);
  field.directions.resize(nv);
  for (int v = 0; v < nv; ++v) setDirection(z[v], basis[v], fixed[v], options, v, &field);
  computeMatchingsAndSingularities(mesh, topology, &field);
  if (options.dipole_distance > 0.0) {
    FieldEnergy system{std::move(weight), std::vector<double>(ne), std::move(fixed)};
    for (int e = 0; e < ne; ++e) system.transport_angle[e] = std::arg(transport[e]) / 4.0;
    cancelDipoles(mesh, topology, system, basis, options.dipole_distance * scale, &field);
  }
  return field;
}

int singularityIndexSumQuarters(const CrossField& field) {
  int sum = 0;
  for (const FieldSingularity& s : field.singularities) sum += s.index_quarters;
  return sum;
}

}  // namespace aq
