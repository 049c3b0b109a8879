#include <gtest/gtest.h>

#include <Eigen/IterativeLinearSolvers>
#include <cstring>
#include <random>

#include "incomplete_cholesky.h"

namespace aq {
namespace {

using SparseMatrix = IncompleteCholesky::SparseMatrix;

// A grid Laplacian plus random rank-one terms (rows of a least-squares
// Jacobian, like the curl system's JᵀJ): positive off-diagonals, so the
// incomplete factorization needs a shift and restarts.
SparseMatrix curlLikeSystem(int side, unsigned seed, double jacobian_weight) {
  const int n = side * side;
  std::vector<Eigen::Triplet<double>> t;
  auto id = [side](int x, int y) { return y * side + x; };
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      t.emplace_back(id(x, y), id(x, y), 1e-2);
      for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (x + dx >= side || y + dy >= side) continue;
        const int a = id(x, y), b = id(x + dx, y + dy);
        t.emplace_back(a, a, 1.0);
        t.emplace_back(b, b, 1.0);
        t.emplace_back(a, b, -1.0);
        t.emplace_back(b, a, -1.0);
      }
    }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> coef(-1.0, 1.0);
  for (int y = 0; y + 1 < side; ++y)
    for (int x = 0; x + 1 < side; ++x) {
      const int v[3] = {id(x, y), id(x + 1, y), id(x, y + 1)};
      double c[3];
      for (double& ci : c) ci = jacobian_weight * coef(rng);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) t.emplace_back(v[a], v[b], c[a] * c[b]);
    }
  SparseMatrix m(n, n);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

Eigen::VectorXd randomVector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng);
  return b;
}

bool bitIdentical(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

// The curl correction was tuned with Eigen's IncompleteCholesky + ConjugateGradient;
// the faster implementation must give the same bits, restarts included.
TEST(IncompleteCholesky, BitIdenticalToEigen) {
  int total_restarts = 0;
  for (unsigned seed = 1; seed <= 4; ++seed)
    for (double weight : {0.5, 10.0, 40.0}) {
      const SparseMatrix a = curlLikeSystem(40, seed, weight);
      const Eigen::VectorXd b = randomVector(static_cast<int>(a.rows()), seed + 100);
      for (int iterations : {1, 7, 30}) {
        Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper,
                                 Eigen::IncompleteCholesky<double>>
            eigen_cg;
        eigen_cg.setTolerance(1e-3);
        eigen_cg.setMaxIterations(iterations);
        eigen_cg.compute(a);
        ASSERT_EQ(eigen_cg.info(), Eigen::Success);
        const Eigen::VectorXd expected = eigen_cg.solve(b);

        IncompleteCholesky ic;
        ASSERT_TRUE(ic.factorize(a));
        const ConjugateGradientResult got = conjugateGradient(a, b, ic, iterations, 1e-3);
        EXPECT_TRUE(bitIdentical(got.x, expected))
            << "seed " << seed << " weight " << weight << " iterations " << iterations
            << ": max difference " << (got.x - expected).cwiseAbs().maxCoeff();
        EXPECT_EQ(got.iterations, eigen_cg.iterations());
        EXPECT_DOUBLE_EQ(got.relative_residual, eigen_cg.error());
        total_restarts += ic.restarts();
      }
    }
  EXPECT_GT(total_restarts, 0) << "the systems should exercise the shift restarts";
}

TEST(IncompleteCholesky, SeparateAnalysisAndSolveConverge) {
  const SparseMatrix a = curlLikeSystem(25, 7, 1.0);
  const Eigen::VectorXd x_true = randomVector(static_cast<int>(a.rows()), 3);
  const Eigen::VectorXd b = a * x_true;
  IncompleteCholesky ic;
  ic.analyzePattern(a);  // pattern first, values later (as the curl correction does)
  ASSERT_TRUE(ic.factorize(a));
  EXPECT_EQ(ic.size(), a.rows());
  const ConjugateGradientResult r = conjugateGradient(a, b, ic, 500, 1e-12);
  EXPECT_LT(r.relative_residual, 1e-12);
  EXPECT_LT((r.x - x_true).norm() / x_true.norm(), 1e-8);
  // Zero right-hand side: zero solution, no iterations.
  const ConjugateGradientResult zero =
      conjugateGradient(a, Eigen::VectorXd::Zero(a.rows()), ic, 10, 1e-3);
  EXPECT_EQ(zero.iterations, 0);
  EXPECT_EQ(zero.x.norm(), 0.0);
}

}  // namespace
}  // namespace aq
