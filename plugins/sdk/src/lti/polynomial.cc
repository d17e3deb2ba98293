#include "servotune/sdk/lti/polynomial.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace servotune::lti {

Eigen::VectorXd PolyMultiply(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  if (p.size() == 0 || q.size() == 0) return Eigen::VectorXd();
  Eigen::VectorXd r = Eigen::VectorXd::Zero(p.size() + q.size() - 1);
  for (Eigen::Index i = 0; i < p.size(); ++i) r.segment(i, q.size()) += p[i] * q;
  return r;
}

Eigen::VectorXd PolyAdd(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  const Eigen::Index n = std::max(p.size(), q.size());
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  r.tail(p.size()) += p;
  r.tail(q.size()) += q;
  return r;
}

Eigen::VectorXd PolyTrimLeadingZeros(const Eigen::VectorXd& p) {
  Eigen::Index first = 0;
  while (first < p.size() && p[first] == 0.0) ++first;
  if (first == p.size()) return Eigen::VectorXd::Zero(1);
  return p.tail(p.size() - first);
}

Eigen::VectorXd PolyFromRoots(const Eigen::VectorXcd& roots) {
  Eigen::VectorXcd c = Eigen::VectorXcd::Zero(roots.size() + 1);
  c[0] = 1.0;
  for (Eigen::Index k = 0; k < roots.size(); ++k) {
    // Multiply the first k+1 coefficients by (x - r_k), from the back so each is read before
    // written.
    for (Eigen::Index i = k + 1; i >= 1; --i) c[i] -= roots[k] * c[i - 1];
  }
  return c.real();
}

Complex PolyEvaluate(const Eigen::VectorXd& p, Complex x) {
  const Eigen::Index n = p.size() - 1;
  if (n < 0) return 0.0;
  if (std::abs(x) <= 1.0) {
    Complex acc = p[0];
    for (Eigen::Index i = 1; i <= n; ++i) acc = acc * x + p[i];
    return acc;
  }
  // p(x) = x^n sum_i p[i] w^i with w = 1/x, |w| < 1.
  const Complex w = 1.0 / x;
  Complex acc = p[n];
  for (Eigen::Index i = n - 1; i >= 0; --i) acc = acc * w + p[i];
  Complex xn = 1.0;
  for (Eigen::Index i = 0; i < n; ++i) xn *= x;
  return xn * acc;
}

namespace {

// Parlett-Reinsch balancing by powers of two (exact in floating point): a diagonal similarity that
// makes row and column norms comparable, so the eigenvalues of a companion matrix with coefficients
// spanning many decades (rad/s polynomials) are computed to full accuracy.
void Balance(Eigen::MatrixXd& a) {
  const Eigen::Index n = a.rows();
  constexpr double kRadix = 2.0;
  bool converged = false;
  while (!converged) {
    converged = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::abs(a(j, i));
        r += std::abs(a(i, j));
      }
      if (c == 0.0 || r == 0.0) continue;
      double g = r / kRadix, f = 1.0;
      const double s = c + r;
      while (c < g) {
        f *= kRadix;
        c *= kRadix * kRadix;
      }
      g = r * kRadix;
      while (c > g) {
        f /= kRadix;
        c /= kRadix * kRadix;
      }
      if ((c + r) / f < 0.95 * s) {
        converged = false;
        a.row(i) /= f;
        a.col(i) *= f;
      }
    }
  }
}

}  // namespace

Eigen::VectorXcd PolyRoots(const Eigen::VectorXd& p_in) {
  const Eigen::VectorXd p = PolyTrimLeadingZeros(p_in);
  const Eigen::Index n = p.size() - 1;
  if (n <= 0) return Eigen::VectorXcd();
  if (n == 1) return Eigen::VectorXcd::Constant(1, -p[1] / p[0]);
  if (n == 2) {
    // Quadratic formula in the cancellation-free form.
    const double a = p[0], b = p[1], c = p[2];
    const double disc = b * b - 4.0 * a * c;
    Eigen::VectorXcd r(2);
    if (disc >= 0.0) {
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      r[0] = q / a;
      r[1] = q != 0.0 ? c / q : 0.0;
    } else {
      const double re = -b / (2.0 * a), im = std::sqrt(-disc) / (2.0 * std::abs(a));
      r[0] = Complex(re, im);
      r[1] = Complex(re, -im);
    }
    return r;
  }
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(n, n);
  companion.row(0) = -p.tail(n).transpose() / p[0];
  companion.diagonal(-1).setOnes();
  Balance(companion);
  Eigen::EigenSolver<Eigen::MatrixXd> eig(companion, /*computeEigenvectors=*/false);
  return eig.eigenvalues();
}

}  // namespace servotune::lti
