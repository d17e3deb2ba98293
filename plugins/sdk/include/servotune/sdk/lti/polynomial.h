// Real polynomials as coefficient vectors in DESCENDING powers, p(x) = p[0] x^n + ... + p[n], the
// convention of the continuous transfer functions (ContinuousTf) and of MATLAB/scipy `poly`.
#pragma once

#include <Eigen/Dense>
#include <complex>

namespace servotune::lti {

using Complex = std::complex<double>;

// p * q (coefficient convolution).
Eigen::VectorXd PolyMultiply(const Eigen::VectorXd& p, const Eigen::VectorXd& q);

// p + q, aligned at the constant term.
Eigen::VectorXd PolyAdd(const Eigen::VectorXd& p, const Eigen::VectorXd& q);

// p with its leading (highest-power) exact zeros removed; a zero polynomial becomes [0].
Eigen::VectorXd PolyTrimLeadingZeros(const Eigen::VectorXd& p);

// The monic polynomial prod_i (x - r_i). The roots must be closed under conjugation (complex roots
// in conjugate pairs); the imaginary round-off of the product is dropped.
Eigen::VectorXd PolyFromRoots(const Eigen::VectorXcd& roots);

// p(x) by Horner's rule on a complex argument. For |x| > 1 evaluates x^n p_rev(1/x) instead, so a
// high-order polynomial at a large argument neither overflows early nor loses the low-order terms.
Complex PolyEvaluate(const Eigen::VectorXd& p, Complex x);

// The roots of p (leading coefficient non-zero, trimmed), as the eigenvalues of the balanced
// companion matrix. Complex roots come in exact conjugate pairs; real roots have zero imaginary
// part.
Eigen::VectorXcd PolyRoots(const Eigen::VectorXd& p);

}  // namespace servotune::lti
