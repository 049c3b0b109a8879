// Preconditioned conjugate gradients for the multigrid-preconditioned
// solvers (cross field: complex Hermitian; parameterization: real 4×4 blocks).
// Eigen's dot() is conjugate-linear in its first argument, so one template
// serves both.
#pragma once

#include <cmath>

namespace aq {

/// Solves A x = b from `guess` (used when sized like b) until the residual is
/// below tolerance · |b| or after max_iterations. multiply(x, y): y = A x;
/// precondition(r): z ≈ A⁻¹ r with a Hermitian positive definite operator.
template <typename Vector, typename Multiply, typename Precondition>
Vector preconditionedConjugateGradient(const Vector& b, const Vector& guess, double tolerance,
                                       int max_iterations, Multiply&& multiply,
                                       Precondition&& precondition) {
  const auto n = b.size();
  Vector x = guess.size() == n ? guess : Vector(Vector::Zero(n));
  Vector r(n), ap(n);
  multiply(x, ap);
  r = b - ap;
  const double bnorm = b.norm();
  if (!(bnorm > 0.0)) return Vector::Zero(n);
  Vector z = precondition(r);
  Vector p = z;
  auto rz = r.dot(z);
  for (int it = 0; it < max_iterations && r.norm() > tolerance * bnorm; ++it) {
    multiply(p, ap);
    const auto alpha = rz / p.dot(ap);
    x += alpha * p;
    r -= alpha * ap;
    z = precondition(r);
    const auto rz_next = r.dot(z);
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  return x;
}

}  // namespace aq
