#include "pgp.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <functional>
#include <future>
#include <optional>
#include <string>

#include "errors.h"
#include "incomplete_cholesky.h"
#include "parallel.h"
#include "pcg.h"

namespace aq {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Quarter turn of a tangent vector about the normal (the cross branch step).
Vec3 quarterTurn(const Vec3& d, const Vec3& n, int r) {
  Vec3 x = d;
  for (int i = 0; i < r; ++i) x = n.cross(x);
  return x;
}

Vec3 projectUnit(const Vec3& v, const Vec3& n) {
  Vec3 t = v - v.dot(n) * n;
  const double len = t.norm();
  if (len < 1e-300) {
    // Any tangent vector: the direction is undefined here.
    t = std::abs(n.x()) < 0.9 ? n.cross(Vec3::UnitX()) : n.cross(Vec3::UnitY());
    return t.normalized();
  }
  return t / len;
}

double cotan(const Vec3& a, const Vec3& b) {
  const double s = a.cross(b).norm();
  return a.dot(b) / std::max(s, 1e-300);
}

void checkStarIndex(const PgpOptions& options, const Topology& topology, const char* what) {
  if (options.star_index && !options.star_index->fits(topology))
    throw InvalidInputError(std::string(what) + ": the star index is not this topology's");
}

void checkField(const TriangleMesh& mesh, const Topology& topology, const CrossField& field) {
  if (static_cast<int>(field.normals.size()) != mesh.numVertices() ||
      static_cast<int>(field.directions.size()) != mesh.numVertices())
    throw InvalidInputError("parameterization: cross field size does not match the mesh");
  if (topology.numVertices() != mesh.numVertices() || topology.numFaces() != mesh.numFaces())
    throw InvalidInputError("parameterization: topology does not match the mesh");
}

VertexStars vertexStars(const Topology& topo) {
  const int n = topo.numVertices();
  std::vector<int> count(n + 1, 1);  // capacity: self + one per halfedge incidence
  for (int h = 0; h < topo.numHalfedges(); ++h) {
    ++count[topo.from(h)];
    ++count[topo.to(h)];
  }
  std::vector<int> cap_start(n + 1, 0);
  for (int v = 0; v < n; ++v) cap_start[v + 1] = cap_start[v] + count[v];
  std::vector<int> raw(cap_start[n]), fill(cap_start.begin(), cap_start.end() - 1);
  for (int v = 0; v < n; ++v) raw[fill[v]++] = v;
  for (int h = 0; h < topo.numHalfedges(); ++h) {
    raw[fill[topo.from(h)]++] = topo.to(h);
    raw[fill[topo.to(h)]++] = topo.from(h);
  }
  VertexStars stars;
  stars.start.assign(n + 1, 0);
  stars.col.reserve(raw.size() / 2 + n);
  for (int v = 0; v < n; ++v) {
    auto first = raw.begin() + cap_start[v], last = raw.begin() + cap_start[v + 1];
    std::sort(first, last);
    last = std::unique(first, last);
    stars.col.insert(stars.col.end(), first, last);
    stars.start[v + 1] = static_cast<int>(stars.col.size());
  }
  return stars;
}

// Smallest eigenvector of the 4n×4n PGP form for large meshes: aggregation
// multigrid over 4×4 blocks (the counterpart of the cross field's complex
// solver: every unknown carries an orthogonal 4×4 "phase" to its aggregate
// root instead of a complex unit), cascadic start from the coarsest level,
// then inexact inverse iterations by multigrid-preconditioned CG. A direct
// LDLᵀ of the 4n system fills in as n^1.5 (seconds at 100k triangles).
class BlockEigenSolver {
 public:
  using Mat4 = Eigen::Matrix4d;
  using Vec4 = Eigen::Vector4d;

  /// Block k of the form in compact form: u = gather(x_col) (a signed
  /// permutation, `kGather`), then the rotation pair y = (c0 u0 + s0 u1,
  /// c0 u1 − s0 u0, c1 u2 + s1 u3, c1 u3 − s1 u2). Every block of the PGP form
  /// is one: −w Bᵀ Pʳ, its transpose, or d·I. A quarter of a Mat4's memory,
  /// and the same bits: each output sums the same two products.
  struct RotationBlock {
    double c0, s0, c1, s1;
  };
  static constexpr int kGatherIdentity = 4;  // the diagonal's gather: u = x

  /// The symmetric form as block CSR (rows sorted by column, both triangles):
  /// `val` (general blocks), or `rot` and `gather` (compact blocks).
  struct Matrix {
    int n = 0;
    std::vector<int> start, col;
    std::vector<Mat4> val;
    std::vector<RotationBlock> rot;
    std::vector<uint8_t> gather;
  };

  /// Consumes the matrix.
  explicit BlockEigenSolver(Matrix&& form) {
    levels_.emplace_back();
    Level& l0 = levels_.back();
    l0.n = form.n;
    l0.start = std::move(form.start);
    l0.col = std::move(form.col);
    l0.val = std::move(form.val);
    l0.rot = std::move(form.rot);
    l0.gather = std::move(form.gather);
    invertDiagonal(&l0);
    while (levels_.back().n > kCoarsest) {
      Level& fine = levels_.back();
      const int nc = aggregate(&fine);
      if (nc * 10 > fine.n * 9) break;
      Level coarse;
      galerkin(fine, nc, &coarse);
      levels_.push_back(std::move(coarse));
    }
    for (Level& l : levels_) {
      l.x = Eigen::VectorXd::Zero(4 * l.n);
      l.b = Eigen::VectorXd::Zero(4 * l.n);
    }
    Level& last = levels_.back();
    std::vector<Eigen::Triplet<double>> trip;
    for (int i = 0; i < last.n; ++i)
      for (int k = last.start[i]; k < last.start[i + 1]; ++k)
        for (int a = 0; a < 4; ++a)
          for (int b = 0; b < 4; ++b)
            if (const double v = last.block(k)(a, b); v != 0.0)
              trip.emplace_back(4 * i + a, 4 * last.col[k] + b, v);
    Eigen::SparseMatrix<double> a(4 * last.n, 4 * last.n);
    a.setFromTriplets(trip.begin(), trip.end());
    direct_.compute(a);
    ok_ = direct_.info() == Eigen::Success;
  }
  bool ok() const { return ok_; }

  /// Multigrid-preconditioned CG on the (finest-level) system.
  Eigen::VectorXd solve(const Eigen::VectorXd& b, const Eigen::VectorXd& guess, double tol) {
    return pcg(b, guess, tol);
  }

  Eigen::VectorXd smallestEigenvector(int refinements) {
    const size_t nl = levels_.size();
    Eigen::VectorXd x(4 * levels_.back().n);
    uint64_t state = 0x9E3779B97F4A7C15ull;
    for (Eigen::Index k = 0; k < x.size(); ++k) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      x[k] = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    }
    x.normalize();
    for (int it = 0; it < 10; ++it) {
      x = direct_.solve(x);
      x.normalize();
    }
    for (size_t l = nl - 1; l-- > 0;) {
      const Level& level = levels_[l];
      Eigen::VectorXd fine(4 * level.n);
      for (int i = 0; i < level.n; ++i)
        fine.segment<4>(4 * i) = level.orient[i] * x.segment<4>(4 * level.agg[i]);
      x = std::move(fine);
      for (int sweep = 0; sweep < kCascadicSweeps; ++sweep) {
        Eigen::VectorXd ax(x.size());
        multiply(level, x, ax);
        const double mu = x.dot(ax) / x.squaredNorm();
        shiftedGaussSeidel(level, mu, &x, sweep % 2 == 0);
      }
      x.normalize();
    }
    Eigen::VectorXd guess;
    for (int it = 0; it < refinements; ++it) {
      Eigen::VectorXd y = solve(x, guess, kEigenTolerance);
      const double norm = y.norm();
      if (!(norm > 0.0) || !std::isfinite(norm)) break;
      guess = y / x.norm();
      x = y / norm;
    }
    return x;
  }

 private:
  static constexpr int kCoarsest = 1500;  // blocks solved directly
  // An inexact inverse-iteration step needs a better direction, not a solve:
  // capped because the multigrid convergence weakens with size (torus 1M:
  // residual 0.13 after 25 iterations, 4.7 s; after 10 the output is as good:
  // 99.2 % quads, 28 irregular vertices). The real models reach 1e-2 in 7–9.
  static constexpr int kMaxIterations = 10;
  static constexpr double kEigenTolerance =
      1e-2;  // the cascade is already close: 1e-3 changed nothing measurable
  static constexpr int kCascadicSweeps = 4;

  // u = gather(x): u_a = kGatherSign[g][a] x[kGatherIndex[g][a]]; g = r < 4
  // is −Pʳ, g = 4 the identity.
  static constexpr int kGatherIndex[5][4] = {
      {0, 1, 2, 3}, {2, 3, 0, 1}, {0, 1, 2, 3}, {2, 3, 0, 1}, {0, 1, 2, 3}};
  static constexpr double kGatherSign[5][4] = {
      {-1, -1, -1, -1}, {-1, -1, -1, 1}, {-1, 1, -1, 1}, {-1, 1, -1, -1}, {1, 1, 1, 1}};

  struct Level {
    int n = 0;
    std::vector<int> start, col;
    std::vector<Mat4> val, dinv;      // general blocks (coarse levels)
    std::vector<Vec4> dinv_diagonal;  // compact blocks: dinv is diagonal
    std::vector<RotationBlock> rot;   // compact blocks (the finest level)
    std::vector<uint8_t> gather;
    std::vector<int> agg;
    std::vector<Mat4> orient;  // X_i ≈ orient[i] X_coarse[agg[i]]
    Eigen::VectorXd x, b;

    bool compact() const { return !rot.empty(); }
    /// Block k times x's segment of its column.
    Vec4 times(int k, const Eigen::VectorXd& x) const {
      if (!compact()) return val[k] * x.segment<4>(4 * col[k]);
      const double* xc = x.data() + 4 * col[k];
      const int g = gather[k];
      const double u0 = kGatherSign[g][0] * xc[kGatherIndex[g][0]];
      const double u1 = kGatherSign[g][1] * xc[kGatherIndex[g][1]];
      const double u2 = kGatherSign[g][2] * xc[kGatherIndex[g][2]];
      const double u3 = kGatherSign[g][3] * xc[kGatherIndex[g][3]];
      const RotationBlock& q = rot[k];
      return Vec4(q.c0 * u0 + q.s0 * u1, q.c0 * u1 - q.s0 * u0, q.c1 * u2 + q.s1 * u3,
                  q.c1 * u3 - q.s1 * u2);
    }
    /// Block k as a matrix (zeros +0, as the general blocks hold them).
    Mat4 block(int k) const {
      if (!compact()) return val[k];
      const int g = gather[k];
      const RotationBlock& q = rot[k];
      const double rows[4][2] = {{q.c0, q.s0}, {-q.s0, q.c0}, {q.c1, q.s1}, {-q.s1, q.c1}};
      Mat4 m = Mat4::Zero();
      for (int a = 0; a < 4; ++a)
        for (int t = 0; t < 2; ++t) {
          const int j = (a / 2) * 2 + t;  // the row's two inputs: u_j
          m(a, kGatherIndex[g][j]) += rows[a][t] * kGatherSign[g][j];
        }
      return m;
    }
  };

  // Galerkin operator Pᵀ A P of the aggregation (P: orient blocks), one
  // coarse row at a time: no triplet list (at a million triangles one would
  // hold every fine block again, ~0.5 GB).
  static void galerkin(const Level& fine, int nc, Level* coarse) {
    std::vector<int> member_start(nc + 1, 0), members(fine.n);
    for (int i = 0; i < fine.n; ++i) ++member_start[fine.agg[i] + 1];
    for (int c = 0; c < nc; ++c) member_start[c + 1] += member_start[c];
    std::vector<int> fill(member_start.begin(), member_start.end() - 1);
    for (int i = 0; i < fine.n; ++i) members[fill[fine.agg[i]]++] = i;
    coarse->n = nc;
    coarse->start.assign(nc + 1, 0);
    coarse->col.clear();
    coarse->val.clear();
    std::vector<int> slot(nc, -1), cols, order;
    std::vector<Mat4> acc;
    for (int c = 0; c < nc; ++c) {
      cols.clear();
      acc.clear();
      for (int m = member_start[c]; m < member_start[c + 1]; ++m) {
        const int i = members[m];
        const Mat4 left = fine.orient[i].transpose();
        for (int k = fine.start[i]; k < fine.start[i + 1]; ++k) {
          const int j = fine.col[k], cj = fine.agg[j];
          const Mat4 block = left * fine.block(k) * fine.orient[j];
          if (slot[cj] < 0) {
            slot[cj] = static_cast<int>(cols.size());
            cols.push_back(cj);
            acc.push_back(block);
          } else {
            acc[slot[cj]] += block;
          }
        }
      }
      order.resize(cols.size());
      for (size_t q = 0; q < order.size(); ++q) order[q] = static_cast<int>(q);
      std::sort(order.begin(), order.end(), [&](int a, int b) { return cols[a] < cols[b]; });
      for (int q : order) {
        coarse->col.push_back(cols[q]);
        coarse->val.push_back(acc[q]);
        slot[cols[q]] = -1;
      }
      coarse->start[c + 1] = static_cast<int>(coarse->col.size());
    }
    invertDiagonal(coarse);
  }

  // The Gauss–Seidel sweeps' inverse diagonal blocks.
  static void invertDiagonal(Level* l) {
    l->dinv.assign(l->n, Mat4::Identity());
    for (int i = 0; i < l->n; ++i)
      for (int k = l->start[i]; k < l->start[i + 1]; ++k)
        if (l->col[k] == i) l->dinv[i] = l->block(k).inverse();
    if (l->compact()) {
      l->dinv_diagonal.resize(l->n);
      for (int i = 0; i < l->n; ++i) l->dinv_diagonal[i] = l->dinv[i].diagonal();
      std::vector<Mat4>().swap(l->dinv);
    }
  }

  static Mat4 polar(const Mat4& m) {
    Eigen::JacobiSVD<Mat4> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    return svd.matrixU() * svd.matrixV().transpose();
  }

  static int aggregate(Level* level) {
    const int n = level->n;
    std::vector<int>& agg = level->agg;
    std::vector<Mat4>& orient = level->orient;
    agg.assign(n, -1);
    orient.assign(n, Mat4::Identity());
    int count = 0;
    for (int i = 0; i < n; ++i) {
      if (agg[i] >= 0) continue;
      bool free = true;
      for (int k = level->start[i]; k < level->start[i + 1] && free; ++k)
        free = level->col[k] == i || agg[level->col[k]] < 0;
      if (!free) continue;
      agg[i] = count;
      for (int k = level->start[i]; k < level->start[i + 1]; ++k) {
        const int j = level->col[k];
        if (j == i) continue;
        const Mat4 q = level->block(k);
        if (q.squaredNorm() == 0.0) continue;
        agg[j] = count;
        // Row i holds Q_ij = −w R with X_i ≈ R X_j, so X_j ≈ polar(−Q_ij)ᵀ X_i.
        orient[j] = polar(-q).transpose();
      }
      ++count;
    }
    for (int i = 0; i < n; ++i) {
      if (agg[i] >= 0) continue;
      int best = -1, best_k = -1;
      double strength = 0.0;
      for (int k = level->start[i]; k < level->start[i + 1]; ++k) {
        const int j = level->col[k];
        if (j == i || agg[j] < 0) continue;
        const double s = level->block(k).squaredNorm();
        if (s <= strength) continue;
        best = j;
        best_k = k;
        strength = s;
      }
      if (best < 0) {
        agg[i] = count++;
      } else {
        agg[i] = agg[best];
        orient[i] = polar(-level->block(best_k)) * orient[best];
      }
    }
    return count;
  }

  static void multiply(const Level& l, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
    for (int i = 0; i < l.n; ++i) {
      Vec4 sum = Vec4::Zero();
      for (int k = l.start[i]; k < l.start[i + 1]; ++k) sum += l.times(k, x);
      y.segment<4>(4 * i) = sum;
    }
  }

  static void gaussSeidel(const Level& l, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                          bool forward) {
    for (int q = 0; q < l.n; ++q) {
      const int i = forward ? q : l.n - 1 - q;
      Vec4 sum = b.segment<4>(4 * i);
      for (int k = l.start[i]; k < l.start[i + 1]; ++k)
        if (l.col[k] != i) sum -= l.times(k, x);
      if (l.compact())
        x.segment<4>(4 * i) = l.dinv_diagonal[i].cwiseProduct(sum);
      else
        x.segment<4>(4 * i) = l.dinv[i] * sum;
    }
  }

  static void shiftedGaussSeidel(const Level& l, double mu, Eigen::VectorXd* x, bool forward) {
    if (l.compact()) {
      // The diagonal block is d·I: its Cholesky factor is √(d − μ)·I.
      for (int q = 0; q < l.n; ++q) {
        const int i = forward ? q : l.n - 1 - q;
        Vec4 sum = Vec4::Zero();
        double d = 1.0;
        for (int k = l.start[i]; k < l.start[i + 1]; ++k) {
          if (l.col[k] == i)
            d = l.rot[k].c0 - mu;
          else
            sum -= l.times(k, *x);
        }
        if (d > 0.0) {
          const double root = std::sqrt(d);
          x->segment<4>(4 * i) = (sum / root) / root;
        }
      }
      return;
    }
    for (int q = 0; q < l.n; ++q) {
      const int i = forward ? q : l.n - 1 - q;
      Vec4 sum = Vec4::Zero();
      Mat4 d = Mat4::Identity();
      for (int k = l.start[i]; k < l.start[i + 1]; ++k) {
        if (l.col[k] == i)
          d = l.block(k) - mu * Mat4::Identity();
        else
          sum -= l.times(k, *x);
      }
      Eigen::LLT<Mat4> llt(d);
      if (llt.info() == Eigen::Success) x->segment<4>(4 * i) = llt.solve(sum);
    }
  }

  void vcycle(size_t li) {
    Level& level = levels_[li];
    if (li + 1 == levels_.size()) {
      level.x = direct_.solve(level.b);
      return;
    }
    Level& coarse = levels_[li + 1];
    level.x.setZero();
    gaussSeidel(level, level.b, level.x, true);
    coarse.b.setZero();
    for (int i = 0; i < level.n; ++i) {
      Vec4 r = level.b.segment<4>(4 * i);
      for (int k = level.start[i]; k < level.start[i + 1]; ++k) r -= level.times(k, level.x);
      coarse.b.segment<4>(4 * level.agg[i]) += level.orient[i].transpose() * r;
    }
    vcycle(li + 1);
    for (int i = 0; i < level.n; ++i)
      level.x.segment<4>(4 * i) += level.orient[i] * coarse.x.segment<4>(4 * level.agg[i]);
    gaussSeidel(level, level.b, level.x, false);
  }

  Eigen::VectorXd pcg(const Eigen::VectorXd& b, const Eigen::VectorXd& guess, double tol) {
    return preconditionedConjugateGradient(
        b, guess, tol, kMaxIterations,
        [this](const Eigen::VectorXd& x, Eigen::VectorXd& y) { multiply(levels_[0], x, y); },
        [this](const Eigen::VectorXd& r) {
          levels_[0].b = r;
          vcycle(0);
          return levels_[0].x;
        });
  }

  std::vector<Level> levels_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> direct_;
  bool ok_ = false;
};

// Follows a component through r quarter turns P(u, v) = (v, −u), i.e.
// out0 = in1, out1 = −in0. Forward: where input component c lands in P^r x;
// backward: which input component output component c reads. *sign: the sign.
int turnComponent(int r, int c, bool forward, int* sign) {
  *sign = 1;
  for (int i = 0; i < r; ++i) {
    if (c == (forward ? 0 : 1)) *sign = -*sign;
    c = 1 - c;
  }
  return c;
}

// Component c' of P^r y is sign * y[src].
inline void rotSource(int r, int c_out, int* src, int* sign) {
  *src = turnComponent(r, c_out, false, sign);
}

// Rescales the expected per-edge phase changes by exp(mean log-scale of the
// endpoints) so that their circulation around every non-singular face is as
// close to zero as possible (least squares, smoothness-regularized).
// star_index: the topology's, or null to build it here when needed.
// compute_phases() fills *delta_io: it is called once the system's ordering
// is under way (natively on a second thread), since it needs the matchings only.
void correctCurl(const Topology& topo, const std::vector<int>& matching, const PgpOptions& opt,
                 const StarIndex* star_index, const std::function<void()>& compute_phases,
                 std::vector<Vec2>* delta_io) {
  std::vector<Vec2>& delta = *delta_io;
  const int n = topo.numVertices(), nf = topo.numFaces(), ne = topo.numEdges();
  if (n == 0 || nf == 0) {
    compute_phases();
    return;
  }
  std::vector<char> skip(nf, 0);
  for (int f = 0; f < nf; ++f)
    skip[f] = (matching[3 * f] + matching[3 * f + 1] + matching[3 * f + 2]) % 4 != 0;
  // Face-chart rotation of each corner (rotation part of cornerToFace).
  auto cornerRot = [&](int f, int c) {
    if (c == 0) return 0;
    if (c == 1) return matching[3 * f] % 4;
    return (4 - matching[3 * f + 2] % 4) % 4;
  };
  Eigen::VectorXd s = Eigen::VectorXd::Zero(2 * n);
  std::vector<Vec2> cur(ne);
  // Large meshes take the iterative path: two Gauss–Newton steps of 30
  // incomplete-Cholesky CG iterations, one from 20k vertices on (each costs
  // ~6 µs per vertex; torus 100k: 104 singular faces without correction, 14
  // after two steps, 0 after one; on a 1080-vertex torus one step leaves 2).
  // Converged solves gave more singular faces and fewer quads on the bunny and
  // the rocker arm: the partial solve also smooths.
  const bool iterative = opt.multigrid_min_vertices > 0 && n >= opt.multigrid_min_vertices;
  int gn_steps = iterative ? std::min(opt.curl_iterations, n < 20000 ? 2 : 1) : opt.curl_iterations;
  // The normalized system does not depend on ω (every term scales with it),
  // so a cached solution for this mesh and field is reused as is.
  if (opt.curl_cache && static_cast<int>(opt.curl_cache->size()) == 2 * n) {
    s = Eigen::Map<const Eigen::VectorXd>(opt.curl_cache->data(), 2 * n);
    gn_steps = 0;
  }
  // Fixed sparsity of the 2n×2n system: variable (v, c) couples with (u, c')
  // for u = v or a neighbour of v. Vertex rows are sorted neighbour lists;
  // scalar row 2v+c holds 2·deg(v) entries (u, 0), (u, 1) in that order.
  std::optional<StarIndex> own_index;
  const StarIndex* index = star_index;
  std::vector<double> values;
  auto slot = [&](int v, int k, int c, int c2) {
    const int row = index->stars.start[v];
    const int deg = index->stars.start[v + 1] - row;
    return 4 * row + c * 2 * deg + 2 * (k - row) + c2;
  };
  // The system as a sparse matrix: the entries p with value(p) != 0, in slot
  // order (sorted rows), which drops the slots' structural zeros.
  auto sparseOf = [&](auto&& value) {
    const VertexStars& stars = index->stars;
    Eigen::SparseMatrix<double> m(2 * n, 2 * n);
    m.resizeNonZeros(static_cast<Eigen::Index>(4 * stars.col.size()));
    int* outer = m.outerIndexPtr();
    int* inner = m.innerIndexPtr();
    double* val = m.valuePtr();
    int nnz = 0;
    outer[0] = 0;
    for (int v = 0; v < n; ++v)
      for (int c = 0; c < 2; ++c) {
        for (int k = stars.start[v]; k < stars.start[v + 1]; ++k)
          for (int c2 = 0; c2 < 2; ++c2) {
            const double x = value(slot(v, k, c, c2));
            if (x == 0.0) continue;
            inner[nnz] = 2 * stars.col[k] + c2;
            val[nnz++] = x;
          }
        outer[2 * v + c + 1] = nnz;
      }
    m.resizeNonZeros(nnz);
    return m;
  };
  if (gn_steps > 0) {
    if (!index) index = &own_index.emplace(topo);
    values.assign(4 * index->stars.col.size(), 0.0);
  }
  // The unknowns an edge's component couples: (i, c) with j's matched component.
  std::vector<std::array<std::pair<int, int>, 2>> coupled(ne);
  for (int e = 0; e < ne; ++e) {
    const int h = topo.edgeHalfedge(e);
    for (int c = 0; c < 2; ++c) {
      int src, sg;
      rotSource(matching[h] % 4, c, &src, &sg);
      coupled[e][c] = {2 * topo.from(h) + c, 2 * topo.to(h) + src};
    }
  }
  auto scaleOf = [&](int e, int c, double shift = 0.0) {
    return std::exp(0.5 * (s[coupled[e][c].first] + s[coupled[e][c].second]) - shift);
  };
  // Edge k of face f in the circulation of face component co: the edge's
  // component `comp` (sign `sign`), coupling (corner_from, comp) with
  // (corner_to, comp_to) through the edge's matching.
  struct EdgeTerm {
    int e, comp, corner_from, corner_to, comp_to;
    double sign;
  };
  auto edgeTerm = [&](int f, int co, int k) {
    const int hk = 3 * f + k;
    EdgeTerm t;
    t.e = topo.edge(hk);
    const int h0 = topo.edgeHalfedge(t.e);
    const bool fwd = h0 == hk;
    // from(h0) / to(h0) are corners k, k+1 of f (swapped when h0 is the twin).
    t.corner_from = fwd ? k : (k + 1) % 3;
    t.corner_to = fwd ? (k + 1) % 3 : k;
    int sg, sgj;
    rotSource(cornerRot(f, t.corner_from), co, &t.comp, &sg);
    rotSource(matching[h0] % 4, t.comp, &t.comp_to, &sgj);
    t.sign = (fwd ? 1.0 : -1.0) * sg;
    return t;
  };
  using FaceTerms = std::array<EdgeTerm, 3>;
  auto faceTerms = [&](int f, int co) {
    return FaceTerms{edgeTerm(f, co, 0), edgeTerm(f, co, 1), edgeTerm(f, co, 2)};
  };
  // Visits the system entries of one face row: visit(slot, a, b) for the
  // product of the row's variables a and b (2k: corner_from of term k,
  // 2k+1: its corner_to).
  auto forEachFaceEntry = [&](int f, const FaceTerms& t, auto&& visit) {
    for (int a = 0; a < 6; ++a) {
      const EdgeTerm& ta = t[a / 2];
      const int corner_a = a % 2 ? ta.corner_to : ta.corner_from;
      const int comp_a = a % 2 ? ta.comp_to : ta.comp;
      const int va = topo.from(3 * f + corner_a);
      for (int b = 0; b < 6; ++b) {
        const EdgeTerm& tb = t[b / 2];
        const int corner_b = b % 2 ? tb.corner_to : tb.corner_from;
        const int comp_b = b % 2 ? tb.comp_to : tb.comp;
        visit(slot(va, index->facePair(f, corner_a, corner_b, va), comp_a, comp_b), a, b);
      }
    }
  };

  // The smoothness term of edge e's component c: visit(slot, sign) for the
  // entries (i, c)–(i, c), (j, c')–(j, c') with +1 and (i, c)–(j, c'),
  // (j, c')–(i, c) with −1, c' the matched component at j.
  auto forEachEdgeEntry = [&](int e, int c, auto&& visit) {
    const int h = topo.edgeHalfedge(e);
    const int i = topo.from(h), j = topo.to(h);
    const int src = coupled[e][c].second - 2 * j;
    visit(slot(i, index->diagonal[i], c, c), 1.0);
    visit(slot(j, index->diagonal[j], src, src), 1.0);
    visit(slot(i, index->forward[h], c, src), -1.0);
    visit(slot(j, index->backward[h], src, c), -1.0);
  };

  // The pruned pattern depends on the topology and the matchings only, so
  // natively its fill-reducing ordering is computed on a second thread while
  // the first assembles the values (it is a third of the solve's cost).
  IncompleteCholesky ic;
  std::vector<char> structural;
  const bool iterative_solve = iterative && gn_steps > 0;
#ifndef __EMSCRIPTEN__
  std::future<void> ordering;
  if (iterative_solve) {
    structural.assign(values.size(), 0);
    ordering = std::async(std::launch::async, [&] {
      // A face row couples the corners' variables of its chart: on a face
      // that is not skipped (its matchings close up) those are the pairs its
      // edges couple, so the edges' entries hold the faces' too.
      for (int e = 0; e < ne; ++e)
        for (int c = 0; c < 2; ++c)
          forEachEdgeEntry(e, c, [&](int p, double) { structural[p] = 1; });
      for (int v = 0; v < n; ++v)
        for (int c = 0; c < 2; ++c) structural[slot(v, index->diagonal[v], c, c)] = 1;
      const Eigen::SparseMatrix<double> pattern =
          sparseOf([&](int p) { return structural[p] ? 1.0 : 0.0; });
      ic.analyzePattern(pattern);
    });
  }
#endif
  bool ordered_structural = iterative_solve && !structural.empty();  // what ic holds
  compute_phases();
  double mean = 0;
  for (const Vec2& d : delta) mean += d.norm();
  mean = mean / std::max(ne, 1);
  if (!(mean > 0)) return;

  for (int it = 0; it < gn_steps; ++it) {
    for (int e = 0; e < ne; ++e)
      for (int c = 0; c < 2; ++c) cur[e][c] = delta[e][c] * scaleOf(e, c);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * n);
    std::fill(values.begin(), values.end(), 0.0);
    // Rows of J (two per face), accumulated into JᵀJ and Jᵀr directly.
    std::array<double, 6> row_coef;
    for (int f = 0; f < nf; ++f) {
      if (skip[f]) continue;
      for (int co = 0; co < 2; ++co) {
        const FaceTerms terms = faceTerms(f, co);
        double res = 0;
        for (int k = 0; k < 3; ++k) {
          const EdgeTerm& t = terms[k];
          const double coef = t.sign * cur[t.e][t.comp] / mean;
          res += coef;
          row_coef[2 * k] = row_coef[2 * k + 1] = 0.5 * coef;
        }
        for (int k = 0; k < 3; ++k) {
          const EdgeTerm& t = terms[k];
          rhs[2 * topo.from(3 * f + t.corner_from) + t.comp] -= row_coef[2 * k] * res;
          rhs[2 * topo.from(3 * f + t.corner_to) + t.comp_to] -= row_coef[2 * k + 1] * res;
        }
        forEachFaceEntry(f, terms,
                         [&](int p, int a, int b) { values[p] += row_coef[a] * row_coef[b]; });
      }
    }
    const double lam = opt.curl_smoothness;
    for (int e = 0; e < ne; ++e) {
      for (int c = 0; c < 2; ++c) {
        const auto [a, b] = coupled[e][c];
        forEachEdgeEntry(e, c, [&](int p, double sign) { values[p] += sign * lam; });
        const double diff = s[a] - s[b];
        rhs[a] -= lam * diff;
        rhs[b] += lam * diff;
      }
    }
    const double mu = 1e-2 * lam;
    for (int v = 0; v < n; ++v)
      for (int c = 0; c < 2; ++c) {
        values[slot(v, index->diagonal[v], c, c)] += mu;
        rhs[2 * v + c] -= mu * s[2 * v + c];
      }
#ifndef __EMSCRIPTEN__
    if (ordering.valid()) ordering.get();  // structural is complete
#endif
    bool same_pattern = !structural.empty();
    for (size_t p = 0; p < values.size() && same_pattern; ++p)
      same_pattern = structural[p] == (values[p] != 0.0);
    // Couplings exist only between matched components: the slots' structural
    // zeros are dropped (they would double the incomplete factor).
    const Eigen::SparseMatrix<double> A = sparseOf([&](int p) { return values[p]; });
    Eigen::VectorXd ds;
    if (iterative) {
      // Large meshes: a few incomplete-Cholesky CG steps (a direct LDLᵀ fills
      // in as n^1.5); the Gauss–Newton loop continues from the partial step.
      // An exact zero off the structure (a cancellation) changes the pattern.
      if (!same_pattern || !ordered_structural) {
        ic.analyzePattern(A);
        ordered_structural = same_pattern;
      }
      if (!ic.factorize(A)) return;
      ds = conjugateGradient(A, rhs, ic, opt.curl_cg_iterations, 1e-3).x;
    } else {
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
      if (solver.info() != Eigen::Success) return;
      ds = solver.solve(rhs);
    }
    if (!ds.allFinite()) return;
    s += ds;
    // The uniform mode shrinks every circulation at once (all lines sparser):
    // project it out per component so only the variation of density remains.
    for (int c = 0; c < 2; ++c) {
      double m = 0;
      for (int v = 0; v < n; ++v) m += s[2 * v + c];
      m /= n;
      for (int v = 0; v < n; ++v) s[2 * v + c] -= m;
    }
    for (int a = 0; a < 2 * n; ++a) s[a] = std::clamp(s[a], -opt.max_log_scale, opt.max_log_scale);
  }
  if (opt.curl_cache) opt.curl_cache->assign(s.data(), s.data() + s.size());
  // Keep the mean density: remove the mean log-scale.
  const double ms = s.mean();
  for (int e = 0; e < ne; ++e)
    for (int c = 0; c < 2; ++c) delta[e][c] *= scaleOf(e, c, ms);
}

// Per edge: weight and expected phase change (in periods) along the edge.
void edgePhaseChanges(const TriangleMesh& mesh, const Topology& topology, const CrossField& f,
                      double omega, bool cotan_weights, std::vector<double>* weight_out,
                      std::vector<Vec2>* delta_out) {
  const CrossField* field = &f;
  const int ne = topology.numEdges();
  std::vector<double>& weight = *weight_out;
  std::vector<Vec2>& delta = *delta_out;
  weight.assign(ne, 1.0);
  delta.assign(ne, Vec2::Zero());
  if (cotan_weights) {
    std::vector<double> cot(ne, 0.0);
    for (int h = 0; h < topology.numHalfedges(); ++h) {
      const Vec3& a = mesh.positions[topology.from(h)];
      const Vec3& b = mesh.positions[topology.to(h)];
      const Vec3& c = mesh.positions[topology.from(Topology::prev(h))];
      cot[topology.edge(h)] += 0.5 * cotan(a - c, b - c);
    }
    double mean = 0;
    for (double c : cot) mean += std::abs(c);
    mean = ne > 0 ? mean / ne : 1.0;
    for (int e = 0; e < ne; ++e) weight[e] = std::max(cot[e], 0.01 * mean);
  }
  for (int e = 0; e < ne; ++e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    const Vec3& ni = field->normals[i];
    const Vec3& nj = field->normals[j];
    const Vec3 dj = quarterTurn(field->directions[j], nj, field->matching[h]);
    Vec3 nbar = ni + nj;
    nbar = nbar.norm() > 1e-12 ? nbar.normalized() : ni;
    Vec3 di = projectUnit(field->directions[i], nbar);
    Vec3 djp = projectUnit(dj, nbar);
    Vec3 dbar = di + djp;
    dbar = dbar.norm() > 1e-12 ? dbar.normalized() : di;
    const Vec3 edge = mesh.positions[j] - mesh.positions[i];
    delta[e] = Vec2(dbar.dot(edge), nbar.cross(dbar).dot(edge)) * (omega / kTwoPi);
  }
}

}  // namespace

// ---- StarIndex ------------------------------------------------------------

int VertexStars::find(int v, int u) const {
  return static_cast<int>(std::lower_bound(col.begin() + start[v], col.begin() + start[v + 1], u) -
                          col.begin());
}

StarIndex::StarIndex(const Topology& topo) : stars(vertexStars(topo)) {
  const int n = topo.numVertices(), nh = topo.numHalfedges();
  diagonal.resize(n);
  for (int v = 0; v < n; ++v) diagonal[v] = stars.find(v, v);
  forward.resize(nh);
  backward.resize(nh);
  for (int h = 0; h < nh; ++h) forward[h] = stars.find(topo.from(h), topo.to(h));
  for (int h = 0; h < nh; ++h) {
    const int t = topo.twin(h);
    backward[h] = t >= 0 ? forward[t] : stars.find(topo.to(h), topo.from(h));
  }
}

// ---- FrameTransform -------------------------------------------------------

void FrameTransform::mapIsoLine(int c, long level, int* c_out, long* level_out) const {
  int sign;
  const int comp = turnComponent(r, c, true, &sign);
  *c_out = comp;
  *level_out = sign * level + k[comp];
}

// ---- Parameterization -----------------------------------------------------

int Parameterization::numSingularFaces() const {
  int n = 0;
  for (char s : singular) n += s ? 1 : 0;
  return n;
}

std::array<Vec2, 3> Parameterization::faceCoords(const Topology& topology, int f) const {
  std::array<Vec2, 3> x;
  for (int c = 0; c < 3; ++c) x[c] = cornerToFace(f, c).apply(coords[topology.from(3 * f + c)]);
  return x;
}

double meanEdgeLength(const TriangleMesh& mesh, const Topology& topology) {
  double sum = 0;
  for (int e = 0; e < topology.numEdges(); ++e) {
    const int h = topology.edgeHalfedge(e);
    sum += (mesh.positions[topology.to(h)] - mesh.positions[topology.from(h)]).norm();
  }
  return topology.numEdges() > 0 ? sum / topology.numEdges() : 0.0;
}

Parameterization computeParameterization(const TriangleMesh& mesh, const Topology& topology,
                                         const CrossField& field_in, const PgpOptions& options) {
  checkField(mesh, topology, field_in);
  if (!(options.spacing > 0) || !std::isfinite(options.spacing))
    throw InvalidInputError("parameterization: spacing must be positive");
  const CrossField* field = &field_in;
  CrossField matched;
  if (static_cast<int>(field_in.matching.size()) != topology.numHalfedges()) {
    matched = field_in;
    computeMatchingsAndSingularities(mesh, topology, &matched);
    field = &matched;
  }
  const int n = mesh.numVertices();
  const double omega = kTwoPi / options.spacing;

  const int ne = topology.numEdges();
  std::vector<double> weight;
  std::vector<Vec2> delta;
  const bool multigrid = options.multigrid_min_vertices > 0 && n >= options.multigrid_min_vertices;
  // The star index is shared by the curl system and the multigrid blocks.
  std::optional<StarIndex> own_index;
  const StarIndex* star_index = options.star_index;
  checkStarIndex(options, topology, "parameterization");
  if (!star_index && multigrid) star_index = &own_index.emplace(topology);
  auto computePhases = [&] {
    edgePhaseChanges(mesh, topology, *field, omega, options.cotan_weights, &weight, &delta);
  };
  if (options.curl_correction)
    correctCurl(topology, field->matching, options, star_index, computePhases, &delta);
  else
    computePhases();
  if (options.stiff_edges) {
    if (static_cast<int>(options.stiff_edges->size()) != ne)
      throw InvalidInputError("parameterization: stiff edges do not belong to the mesh");
    for (int e = 0; e < ne; ++e)
      if ((*options.stiff_edges)[e]) weight[e] *= options.stiff_weight;
  }

  // Quadratic form Q with x_ᵀ Q x = Σ w |P^r X_j − R(Δ) X_i|².
  using Mat4 = Eigen::Matrix4d;
  Mat4 P1;
  P1 << 0, 0, 1, 0,  //
      0, 0, 0, 1,    //
      1, 0, 0, 0,    //
      0, -1, 0, 0;
  std::vector<Eigen::Triplet<double>> trip;
  // Multigrid: the block CSR is filled in place (no triplets: at a million
  // triangles they alone would take ~0.5 GB).
  BlockEigenSolver::Matrix blocks;
  // Two edges between the same vertices (possible on a manifold) share a
  // block, a sum the compact form cannot hold: such meshes take general blocks.
  bool compact = multigrid && options.compact_blocks;
  if (multigrid) {
    blocks.n = n;
    std::vector<char> used(star_index->stars.col.size(), 0);
    for (int e = 0; e < ne && compact; ++e) {
      const int h = topology.edgeHalfedge(e);
      compact = !used[star_index->forward[h]] && !used[star_index->backward[h]];
      used[star_index->forward[h]] = used[star_index->backward[h]] = 1;
    }
    if (compact) {
      blocks.rot.resize(star_index->stars.col.size());
      blocks.gather.resize(star_index->stars.col.size());
    } else {
      blocks.val.assign(star_index->stars.col.size(), Mat4::Zero());
    }
  } else {
    trip.reserve(static_cast<size_t>(ne) * 32 + 4 * n);
  }
  // Pʳ for halfedge h's matching r (exact: products of signed permutations).
  auto matchingTurn = [&](int h) {
    Mat4 A = Mat4::Identity();
    for (int r = 0; r < field->matching[h] % 4; ++r) A = P1 * A;
    return A;
  };
  // Edge e's block −w Bᵀ P^r between its endpoints.
  auto edgeBlock = [&](int e) {
    const int h = topology.edgeHalfedge(e);
    const Mat4 A = matchingTurn(h);
    Mat4 B = Mat4::Zero();
    for (int c = 0; c < 2; ++c) {
      const double ang = kTwoPi * delta[e][c];
      const double co = std::cos(ang), si = std::sin(ang);
      B(2 * c, 2 * c) = co;
      B(2 * c, 2 * c + 1) = -si;
      B(2 * c + 1, 2 * c) = si;
      B(2 * c + 1, 2 * c + 1) = co;
    }
    return Mat4(-weight[e] * (B.transpose() * A));
  };
  std::vector<double> diag(n, 0.0);
  for (int e = 0; e < ne; ++e) {
    const int h = topology.edgeHalfedge(e);
    diag[topology.from(h)] += weight[e];
    diag[topology.to(h)] += weight[e];
  }
  if (compact) {
    // Edge e's forward block −w Bᵀ Pʳ: gather −Pʳ, then the rotations wBᵀ.
    // Its transpose −w Pʳᵀ B = (Pʳᵀ wB Pʳ)(−Pʳᵀ): gather −P⁻ʳ, then the
    // rotations of wB conjugated by Pʳ (exact: Pʳ is a signed permutation).
    // Every edge owns its two block positions: the edges fill them in parallel.
    parallelFor(0, ne, [&](int e) {
      const int h = topology.edgeHalfedge(e);
      const int r = field->matching[h] % 4;
      const Mat4 A = matchingTurn(h);
      Mat4 wB = Mat4::Zero();
      for (int c = 0; c < 2; ++c) {
        const double ang = kTwoPi * delta[e][c];
        const double wc = weight[e] * std::cos(ang), ws = weight[e] * std::sin(ang);
        wB(2 * c, 2 * c) = wB(2 * c + 1, 2 * c + 1) = wc;
        wB(2 * c, 2 * c + 1) = -ws;
        wB(2 * c + 1, 2 * c) = ws;
      }
      const int f = star_index->forward[h], b = star_index->backward[h];
      blocks.rot[f] = {wB(0, 0), wB(1, 0), wB(2, 2), wB(3, 2)};
      blocks.gather[f] = static_cast<uint8_t>(r);
      const Mat4 conj = A.transpose() * wB * A;
      blocks.rot[b] = {conj(0, 0), conj(0, 1), conj(2, 2), conj(2, 3)};
      blocks.gather[b] = static_cast<uint8_t>((4 - r) % 4);
    });
  } else if (multigrid) {
    // Serial: here edges may share a block position.
    for (int e = 0; e < ne; ++e) {
      const int h = topology.edgeHalfedge(e);
      const Mat4 M = edgeBlock(e);
      blocks.val[star_index->forward[h]] += M;
      blocks.val[star_index->backward[h]] += M.transpose();
    }
  } else {
    for (int e = 0; e < ne; ++e) {
      const int h = topology.edgeHalfedge(e);
      const int i = topology.from(h), j = topology.to(h);
      const Mat4 M = edgeBlock(e);
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          if (M(a, b) == 0.0) continue;
          trip.emplace_back(4 * i + a, 4 * j + b, M(a, b));
          trip.emplace_back(4 * j + b, 4 * i + a, M(a, b));
        }
    }
  }
  double mean_diag = 0;
  for (double d : diag) mean_diag += d;
  mean_diag = n > 0 ? mean_diag / n : 1.0;
  Eigen::SparseMatrix<double> Q;
  if (multigrid) {
    for (int v = 0; v < n; ++v) {
      const double d = diag[v] + options.shift * mean_diag + 1e-300;
      if (compact) {
        blocks.rot[star_index->diagonal[v]] = {d, 0.0, d, 0.0};
        blocks.gather[star_index->diagonal[v]] = BlockEigenSolver::kGatherIdentity;
      } else {
        blocks.val[star_index->diagonal[v]] = d * Mat4::Identity();
      }
    }
    blocks.start = star_index->stars.start;
    blocks.col = star_index->stars.col;
  } else {
    for (int v = 0; v < n; ++v)
      for (int a = 0; a < 4; ++a)
        trip.emplace_back(4 * v + a, 4 * v + a, diag[v] + options.shift * mean_diag + 1e-300);
    Q.resize(4 * n, 4 * n);
    Q.setFromTriplets(trip.begin(), trip.end());
    trip.clear();
    trip.shrink_to_fit();
  }

  Eigen::VectorXd x(4 * n);
  if (multigrid) {
    BlockEigenSolver solver(std::move(blocks));
    if (!solver.ok()) throw ResourceLimitError("parameterization: sparse factorization failed");
    x = solver.smallestEigenvector(options.multigrid_refinements);
  } else {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt;
    ldlt.compute(Q);
    if (ldlt.info() != Eigen::Success)
      throw ResourceLimitError("parameterization: sparse factorization failed");
    // Inverse iteration from a deterministic pseudo-random start.
    uint64_t state = 0x9E3779B97F4A7C15ull;
    for (int k = 0; k < 4 * n; ++k) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      x[k] = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    }
    x.normalize();
    for (int it = 0; it < options.iterations; ++it) {
      x = ldlt.solve(x);
      const double len = x.norm();
      if (!(len > 0) || !std::isfinite(len))
        throw ResourceLimitError("parameterization: inverse iteration diverged");
      x /= len;
    }
  }
  if (!x.allFinite()) throw ResourceLimitError("parameterization: eigenvector diverged");

  Parameterization param;
  param.spacing = options.spacing;
  param.coords.resize(n);
  parallelFor(0, n, [&](int v) {
    for (int c = 0; c < 2; ++c) {
      double a = std::atan2(x[4 * v + 2 * c + 1], x[4 * v + 2 * c]) / kTwoPi;
      if (a < 0) a += 1.0;
      if (a >= 1.0) a -= 1.0;
      param.coords[v][c] = a;
    }
  });

  // Per-edge integer jumps: one unwrap per edge, twins get the exact inverse.
  param.transform.assign(topology.numHalfedges(), FrameTransform());
  for (int e = 0; e < ne; ++e) {
    const int h = topology.edgeHalfedge(e);
    const int i = topology.from(h), j = topology.to(h);
    FrameTransform t;
    t.r = ((field->matching[h] % 4) + 4) % 4;
    const Vec2 xj = FrameTransform::rotate(param.coords[j], t.r);
    const Vec2 target = param.coords[i] + delta[e];
    t.k = {static_cast<int>(std::lround(target[0] - xj[0])),
           static_cast<int>(std::lround(target[1] - xj[1]))};
    param.transform[h] = t;
    const int tw = topology.twin(h);
    if (tw >= 0) param.transform[tw] = t.inverse();
  }
  param.singular.assign(topology.numFaces(), 0);
  for (int f = 0; f < topology.numFaces(); ++f) {
    const FrameTransform loop = param.transform[3 * f]
                                    .compose(param.transform[3 * f + 1])
                                    .compose(param.transform[3 * f + 2]);
    param.singular[f] = loop.isIdentity() ? 0 : 1;
  }
  return param;
}

std::vector<double> computeCurlScales(const TriangleMesh& mesh, const Topology& topology,
                                      const CrossField& field, const PgpOptions& options) {
  checkField(mesh, topology, field);
  if (static_cast<int>(field.matching.size()) != topology.numHalfedges())
    throw InvalidInputError("curl correction: the field has no matchings");
  std::vector<double> weight, scales;
  std::vector<Vec2> delta;
  checkStarIndex(options, topology, "curl correction");
  PgpOptions o = options;
  o.curl_cache = &scales;
  // The normalized system does not depend on the spacing: any ω will do.
  correctCurl(
      topology, field.matching, o, options.star_index,
      [&] { edgePhaseChanges(mesh, topology, field, 1.0, options.cotan_weights, &weight, &delta); },
      &delta);
  if (scales.empty()) scales.assign(2 * static_cast<size_t>(mesh.numVertices()), 0.0);
  return scales;
}

std::vector<double> prolongCurlScales(const std::vector<double>& scales, const Topology& coarse,
                                      const CrossField& coarse_field) {
  const int n = coarse.numVertices();
  if (static_cast<int>(scales.size()) != 2 * n ||
      static_cast<int>(coarse_field.matching.size()) != coarse.numHalfedges())
    throw InvalidInputError("curl correction: scales do not match the mesh");
  std::vector<double> fine(scales);
  fine.resize(2 * (static_cast<size_t>(n) + coarse.numEdges()));
  for (int e = 0; e < coarse.numEdges(); ++e) {
    const int h = coarse.edgeHalfedge(e);
    const int i = coarse.from(h), j = coarse.to(h);
    // The midpoint's direction is i's branch (refineForSpacing): component c
    // pairs with the matched component of j.
    for (int c = 0; c < 2; ++c) {
      int src, sg;
      rotSource(coarse_field.matching[h] % 4, c, &src, &sg);
      fine[2 * (n + e) + c] = 0.5 * (scales[2 * i + c] + scales[2 * j + src]);
    }
  }
  return fine;
}

Parameterization multiplyFrequency(const Parameterization& param, const Topology& topology, int m) {
  if (m < 1) throw InvalidInputError("parameterization: frequency multiplier must be >= 1");
  if (m == 1) return param;
  Parameterization out = param;
  out.spacing = param.spacing / m;
  const int n = static_cast<int>(param.coords.size());
  std::vector<std::array<int, 2>> fl(n);
  for (int v = 0; v < n; ++v)
    for (int c = 0; c < 2; ++c) {
      const double y = m * param.coords[v][c];
      const double f = std::floor(y);
      fl[v][c] = static_cast<int>(f);
      out.coords[v][c] = std::min(y - f, std::nextafter(1.0, 0.0));
    }
  // m x_i = P^r (m x_j) + m k  ⇒  x'_i = P^r x'_j + (P^r fl_j + m k − fl_i).
  for (int h = 0; h < topology.numHalfedges(); ++h) {
    const FrameTransform& t = param.transform[h];
    const std::array<int, 2> pj = FrameTransform::rotate(fl[topology.to(h)], t.r);
    const std::array<int, 2>& fi = fl[topology.from(h)];
    out.transform[h].k = {pj[0] + m * t.k[0] - fi[0], pj[1] + m * t.k[1] - fi[1]};
  }
  return out;
}

RefinedMesh refineForSpacing(const TriangleMesh& mesh, const Topology& topology,
                             const CrossField& field_in, double spacing,
                             double min_edges_per_period, int max_faces) {
  checkField(mesh, topology, field_in);
  RefinedMesh out;
  out.mesh = mesh;
  out.field = field_in;
  if (static_cast<int>(out.field.matching.size()) != topology.numHalfedges())
    computeMatchingsAndSingularities(mesh, topology, &out.field);
  double len = meanEdgeLength(mesh, topology);
  Topology topo = topology;
  while (len > spacing / min_edges_per_period && out.mesh.numFaces() * 4 <= max_faces) {
    const TriangleMesh& m = out.mesh;
    const CrossField& f = out.field;
    TriangleMesh next;
    CrossField nf;
    const int n = m.numVertices();
    next.positions = m.positions;
    nf.normals = f.normals;
    nf.directions = f.directions;
    next.positions.resize(n + topo.numEdges());
    nf.normals.resize(n + topo.numEdges());
    nf.directions.resize(n + topo.numEdges());
    for (int e = 0; e < topo.numEdges(); ++e) {
      const int h = topo.edgeHalfedge(e);
      const int i = topo.from(h), j = topo.to(h);
      next.positions[n + e] = 0.5 * (m.positions[i] + m.positions[j]);
      Vec3 nm = f.normals[i] + f.normals[j];
      nm = nm.norm() > 1e-12 ? nm.normalized() : f.normals[i];
      const Vec3 dj = quarterTurn(f.directions[j], f.normals[j], f.matching[h]);
      nf.normals[n + e] = nm;
      nf.directions[n + e] =
          projectUnit(projectUnit(f.directions[i], nm) + projectUnit(dj, nm), nm);
    }
    next.triangles.reserve(m.triangles.size() * 4);
    for (int t = 0; t < m.numFaces(); ++t) {
      const int a = m.triangles[t][0], b = m.triangles[t][1], c = m.triangles[t][2];
      const int ab = n + topo.edge(3 * t), bc = n + topo.edge(3 * t + 1),
                ca = n + topo.edge(3 * t + 2);
      next.triangles.push_back({a, ab, ca});
      next.triangles.push_back({ab, b, bc});
      next.triangles.push_back({ca, bc, c});
      next.triangles.push_back({ab, bc, ca});
    }
    topo = Topology(next);
    computeMatchingsAndSingularities(next, topo, &nf);
    nf.alignment.clear();
    out.mesh = std::move(next);
    out.field = std::move(nf);
    ++out.levels;
    len *= 0.5;
  }
  return out;
}

}  // namespace aq
