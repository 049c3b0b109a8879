// Incomplete-Cholesky preconditioned conjugate gradients for the curl
// correction of the parameterization (pgp.cpp).
//
// The arithmetic is Eigen's IncompleteCholesky (C.-J. Lin and J. J. Moré,
// "Incomplete Cholesky factorizations with limited memory", SIAM J. Sci.
// Comput. 21(1), 1999: AMD ordering, symmetric scaling, as many entries per
// column as the matrix has, a diagonal shift doubled until the factorization
// succeeds) and Eigen's ConjugateGradient, operation for operation, so the
// results are bit-identical to theirs. What differs is the cost: Eigen keeps
// the columns to update in one std::list per column (an allocation per
// update, and the curl systems restart with a larger shift about eight
// times), and its solve builds five temporaries; here the lists are threaded
// through flat arrays and the solve runs in place.
#pragma once

#include <Eigen/Sparse>

namespace aq {

class IncompleteCholesky {
 public:
  using SparseMatrix = Eigen::SparseMatrix<double>;  // column-major, int indices

  /// Fill-reducing (AMD) ordering of the lower triangle of `a`. Depends on
  /// the pattern only, so it may run before the values are known.
  void analyzePattern(const SparseMatrix& a);
  /// Factorizes `a` (its lower triangle is read) with the ordering of the
  /// last analyzePattern, which must have seen the same pattern. False when
  /// no shift up to 2⁸·10⁻³ made every pivot positive.
  bool factorize(const SparseMatrix& a);
  /// x ≈ A⁻¹ b. x and b may not alias.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;

  int size() const { return static_cast<int>(scale_.size()); }
  /// Failed attempts before the successful shift (diagnostics, tests).
  /// kMaxAttempts when none succeeded.
  int restarts() const { return restarts_; }

 private:
  static constexpr double kInitialShift = 1e-3;  // Eigen's default
  static constexpr int kMaxAttempts = 10;        // Eigen's limit
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> perm_;
  SparseMatrix factor_;  // lower triangular, diagonal first in every column
  Eigen::VectorXd scale_;
  std::vector<int> perm_index_;  // perm_.indices() as a flat array
  int restarts_ = 0;
  bool analyzed_ = false;
};

struct ConjugateGradientResult {
  Eigen::VectorXd x;
  int iterations = 0;
  double relative_residual = 0.0;  // |b − A x| / |b|
};

/// Eigen's conjugate_gradient from x = 0 with an incomplete-Cholesky
/// preconditioner: stops after max_iterations or when |b − A x| < tolerance · |b|.
/// `a` must be symmetric with both triangles stored.
ConjugateGradientResult conjugateGradient(const IncompleteCholesky::SparseMatrix& a,
                                          const Eigen::VectorXd& b,
                                          const IncompleteCholesky& preconditioner,
                                          int max_iterations, double tolerance);

}  // namespace aq
