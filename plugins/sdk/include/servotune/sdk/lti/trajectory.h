// Reference trajectories r(t) made of polynomial pieces, with every derivative at any time: the
// point-to-point moves of the motion systems (the degree-7 rest-to-rest polynomial, M
// Fig. 2.8, 3.4, 4.5) and general polynomial segments. A piece contributes nothing before its
// start, its polynomial on [start, end), and the polynomial's end value, held, after its end; the
// signal is the sum of its pieces. Time in s.
#pragma once

#include <Eigen/Dense>
#include <vector>

namespace servotune::lti {

struct PolynomialPiece {
  double start_s = 0.0;
  double end_s = 0.0;            // > start_s
  Eigen::VectorXd coefficients;  // ascending powers of (t - start_s): q(tau) = sum_k c_k tau^k
};

// The move of `distance` in `duration_s` from `start_s`: distance p(tau), tau = (t - start_s) /
// duration_s, p = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 (zero velocity, acceleration and jerk
// at both ends: bounded snap, the "4th-order" trajectory).
PolynomialPiece RestToRestMove(double start_s, double duration_s, double distance);

class PiecewisePolynomial {
 public:
  void Add(PolynomialPiece piece);

  // r^(order)(t), order >= 0 (right-continuous at the breakpoints).
  double Value(double t, int order = 0) const;
  // r^(order)(t+) - r^(order)(t-): the jump of a derivative at t.
  double Jump(double t, int order) const;
  // The highest power of any piece (0 for a signal without pieces).
  int degree() const;
  // Every start and end, sorted, without repeats.
  std::vector<double> Breakpoints() const;
  const std::vector<PolynomialPiece>& pieces() const { return pieces_; }

 private:
  std::vector<PolynomialPiece> pieces_;
};

// d^order/dtau^order of sum_k c_k tau^k at tau.
double PolynomialDerivative(const Eigen::VectorXd& coefficients, double tau, int order);

}  // namespace servotune::lti
