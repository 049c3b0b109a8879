#include "incomplete_cholesky.h"

#include <Eigen/src/IterativeLinearSolvers/IncompleteLUT.h>  // internal::QuickSplit

#include <Eigen/OrderingMethods>
#include <algorithm>
#include <array>
#include <cmath>
#include <future>
#include <limits>

namespace aq {

namespace {

// One attempt of the factorization at `shift` on the scaled lower triangle
// (vals, rows), which it overwrites with the factor. False at the first pivot
// that is not positive.
bool factorAttempt(int n, const int* col_ptr, double* vals, int* rows, double shift) {
  // Columns waiting to update column j: a list per j threaded through
  // `next` (a column waits in one list at a time), in the order Eigen's
  // std::list would hold them.
  std::vector<int> first(n), head(n, -1), tail(n, -1), next(n);
  std::vector<double> col_vals(n);
  std::vector<int> col_rows(n), col_slot(n, -1);
  auto enqueue = [&](int col, int k) {
    if (k >= col_ptr[col + 1]) return;
    // Move the smallest remaining row to position k: the column it updates next.
    int min_pos = k;
    for (int i = k + 1; i < col_ptr[col + 1]; ++i)
      if (rows[i] < rows[min_pos]) min_pos = i;
    if (rows[min_pos] != rows[k]) {
      std::swap(rows[k], rows[min_pos]);
      std::swap(vals[k], vals[min_pos]);
    }
    first[col] = k;
    const int target = rows[k];
    next[col] = -1;
    if (tail[target] < 0)
      head[target] = col;
    else
      next[tail[target]] = col;
    tail[target] = col;
  };
  for (int j = 0; j < n; ++j) vals[col_ptr[j]] += shift;
  for (int j = 0; j < n; ++j) {
    // Left-looking: column j minus the updates of the columns waiting for it.
    double diagonal = vals[col_ptr[j]];
    int count = 0;
    for (int i = col_ptr[j] + 1; i < col_ptr[j + 1]; ++i) {
      col_vals[count] = vals[i];
      col_rows[count] = rows[i];
      col_slot[rows[i]] = count++;
    }
    for (int k = head[j]; k >= 0;) {
      const int k_next = next[k];
      const int jk = first[k];
      const double v_jk = vals[jk];
      for (int i = jk + 1; i < col_ptr[k + 1]; ++i) {
        const int l = rows[i];
        if (col_slot[l] < 0) {
          col_vals[count] = vals[i] * v_jk;
          col_rows[count] = l;
          col_slot[l] = count++;
        } else {
          col_vals[col_slot[l]] -= vals[i] * v_jk;
        }
      }
      enqueue(k, jk + 1);
      k = k_next;
    }
    if (diagonal <= 0.0) return false;  // not positive definite at this shift
    const double root = std::sqrt(diagonal);
    vals[col_ptr[j]] = root;
    for (int k = 0; k < count; ++k) {
      col_vals[k] /= root;
      vals[col_ptr[col_rows[k]]] -= col_vals[k] * col_vals[k];
    }
    // Keep the p largest entries, p = the column's entries in the matrix.
    const int keep = col_ptr[j + 1] - col_ptr[j] - 1;
    Eigen::Map<Eigen::VectorXd> cv(col_vals.data(), count);
    Eigen::Map<Eigen::VectorXi> cr(col_rows.data(), count);
    Eigen::internal::QuickSplit(cv, cr, keep);
    // Eigen 3.4 clears the slot of the kept entries only: a dropped row
    // keeps a stale slot, which a later column's update then lands in.
    // Done the same way, so the curl correction (tuned with Eigen's solver)
    // keeps its results bit for bit.
    for (int i = col_ptr[j] + 1, c = 0; i < col_ptr[j + 1]; ++i, ++c) {
      vals[i] = col_vals[c];
      rows[i] = col_rows[c];
      col_slot[col_rows[c]] = -1;
    }
    enqueue(j, col_ptr[j] + 1);
  }
  return true;
}

}  // namespace

void IncompleteCholesky::analyzePattern(const SparseMatrix& a) {
  Eigen::AMDOrdering<int> ordering;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> inverse;
  ordering(a.selfadjointView<Eigen::Lower>(), inverse);
  if (inverse.size() > 0)
    perm_ = inverse.inverse();
  else
    perm_.resize(0);
  perm_index_.assign(perm_.indices().data(), perm_.indices().data() + perm_.indices().size());
  analyzed_ = true;
}

bool IncompleteCholesky::factorize(const SparseMatrix& a) {
  if (!analyzed_) analyzePattern(a);
  factor_.resize(a.rows(), a.cols());
  if (perm_.rows() == a.rows()) {
    SparseMatrix permuted(a.rows(), a.cols());
    permuted = a.selfadjointView<Eigen::Lower>().twistedBy(perm_);
    factor_.selfadjointView<Eigen::Lower>() = permuted.selfadjointView<Eigen::Lower>();
  } else {
    factor_.selfadjointView<Eigen::Lower>() = a.selfadjointView<Eigen::Lower>();
  }
  const int n = static_cast<int>(factor_.cols());
  const int nnz = static_cast<int>(factor_.nonZeros());
  double* vals = factor_.valuePtr();
  int* rows = factor_.innerIndexPtr();
  const int* col_ptr = factor_.outerIndexPtr();

  // Symmetric scaling by the fourth root of the column norms.
  scale_.setZero(n);
  for (int j = 0; j < n; ++j)
    for (int k = col_ptr[j]; k < col_ptr[j + 1]; ++k) {
      scale_[j] += vals[k] * vals[k];
      if (rows[k] != j) scale_[rows[k]] += vals[k] * vals[k];
    }
  scale_ = scale_.cwiseSqrt().cwiseSqrt();
  for (int j = 0; j < n; ++j)
    scale_[j] = scale_[j] > std::numeric_limits<double>::min() ? 1.0 / scale_[j] : 1.0;
  double min_diagonal = std::numeric_limits<double>::max();
  for (int j = 0; j < n; ++j) {
    for (int k = col_ptr[j]; k < col_ptr[j + 1]; ++k) vals[k] *= scale_[j] * scale_[rows[k]];
    min_diagonal = std::min(vals[col_ptr[j]], min_diagonal);
  }
  const std::vector<double> saved_vals(vals, vals + nnz);
  const std::vector<int> saved_rows(rows, rows + nnz);

  // Eigen's shifts: 0 (or enough to make the diagonal positive), then
  // doubled from kInitialShift at every failure, ten attempts in all.
  std::array<double, kMaxAttempts> shifts;
  shifts[0] = min_diagonal <= 0.0 ? kInitialShift - min_diagonal : 0.0;
  for (int k = 1; k < kMaxAttempts; ++k) shifts[k] = std::max(kInitialShift, 2.0 * shifts[k - 1]);
  // Attempt k on a copy of the scaled matrix in (v, r).
  auto attempt = [&](int k, double* v, int* r) {
    std::copy(saved_vals.begin(), saved_vals.end(), v);
    std::copy(saved_rows.begin(), saved_rows.end(), r);
    return factorAttempt(n, col_ptr, v, r, shifts[k]);
  };
  // The result is the first attempt that succeeds. The attempts are
  // independent, so natively two run at a time (the curl systems fail about
  // eight times, the last failures late in the matrix).
  std::vector<double> vals_next(nnz);
  std::vector<int> rows_next(nnz);
  for (int k = 0; k < kMaxAttempts; k += 2) {
    const bool pair = k + 1 < kMaxAttempts;
    bool next_ok = false;
#ifndef __EMSCRIPTEN__
    std::future<bool> next;
    if (pair)
      next = std::async(std::launch::async,
                        [&] { return attempt(k + 1, vals_next.data(), rows_next.data()); });
    const bool ok = attempt(k, vals, rows);
    if (next.valid()) next_ok = next.get();
#else
    const bool ok = attempt(k, vals, rows);
    if (pair && !ok) next_ok = attempt(k + 1, vals_next.data(), rows_next.data());
#endif
    if (ok) {
      restarts_ = k;
      return true;
    }
    if (next_ok) {
      std::copy(vals_next.begin(), vals_next.end(), vals);
      std::copy(rows_next.begin(), rows_next.end(), rows);
      restarts_ = k + 1;
      return true;
    }
  }
  restarts_ = kMaxAttempts;
  return false;
}

void IncompleteCholesky::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  const int n = size();
  x.resize(n);
  const bool permuted = !perm_index_.empty();
  if (permuted) {
    for (int i = 0; i < n; ++i) x[perm_index_[i]] = b[i];
  } else {
    x = b;
  }
  for (int i = 0; i < n; ++i) x[i] = scale_[i] * x[i];
  const double* vals = factor_.valuePtr();
  const int* rows = factor_.innerIndexPtr();
  const int* col_ptr = factor_.outerIndexPtr();
  // L y = x (columns: scatter), as Eigen's column-major forward substitution.
  for (int j = 0; j < n; ++j) {
    double& t = x[j];
    if (t == 0.0) continue;
    int k = col_ptr[j];
    while (k < col_ptr[j + 1] && rows[k] < j) ++k;
    t /= vals[k];
    for (++k; k < col_ptr[j + 1]; ++k) x[rows[k]] -= t * vals[k];
  }
  // Lᵀ z = y (rows of Lᵀ are columns of L: gather), backwards.
  for (int i = n - 1; i >= 0; --i) {
    double t = x[i];
    int k = col_ptr[i];
    while (k < col_ptr[i + 1] && rows[k] < i) ++k;
    const double diagonal = vals[k];
    for (++k; k < col_ptr[i + 1]; ++k) t -= vals[k] * x[rows[k]];
    x[i] = t / diagonal;
  }
  for (int i = 0; i < n; ++i) x[i] = scale_[i] * x[i];
  if (permuted) {
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) y[i] = x[perm_index_[i]];
    x.swap(y);
  }
}

ConjugateGradientResult conjugateGradient(const IncompleteCholesky::SparseMatrix& a,
                                          const Eigen::VectorXd& b,
                                          const IncompleteCholesky& preconditioner,
                                          int max_iterations, double tolerance) {
  const Eigen::Index n = a.cols();
  ConjugateGradientResult out;
  Eigen::VectorXd& x = out.x;
  x.setZero(n);
  const auto rows = a.transpose();  // row-major view: A is symmetric
  Eigen::VectorXd residual = b - rows * x;
  const double b_norm2 = b.squaredNorm();
  if (b_norm2 == 0) {
    x.setZero();
    return out;
  }
  const double threshold =
      std::max(tolerance * tolerance * b_norm2, std::numeric_limits<double>::min());
  double residual_norm2 = residual.squaredNorm();
  if (residual_norm2 < threshold) {
    out.relative_residual = std::sqrt(residual_norm2 / b_norm2);
    return out;
  }
  Eigen::VectorXd p(n), z(n), tmp(n);
  preconditioner.solve(residual, p);
  double abs_new = residual.dot(p);
  int i = 0;
  while (i < max_iterations) {
    tmp.noalias() = rows * p;
    const double alpha = abs_new / p.dot(tmp);
    x += alpha * p;
    residual -= alpha * tmp;
    residual_norm2 = residual.squaredNorm();
    if (residual_norm2 < threshold) break;
    preconditioner.solve(residual, z);
    const double abs_old = abs_new;
    abs_new = residual.dot(z);
    const double beta = abs_new / abs_old;
    p = z + beta * p;
    ++i;
  }
  out.relative_residual = std::sqrt(residual_norm2 / b_norm2);
  out.iterations = i;
  return out;
}

}  // namespace aq
