#include "servotune/sdk/lti/trajectory.h"

#include <algorithm>
#include <cmath>

namespace servotune::lti {

double PolynomialDerivative(const Eigen::VectorXd& coefficients, double tau, int order) {
  double value = 0.0;
  for (Eigen::Index k = coefficients.size() - 1; k >= order; --k) {
    double c = coefficients[k];
    for (int d = 0; d < order; ++d) c *= static_cast<double>(k - d);
    value = value * tau + c;  // Horner in tau over the powers k - order
  }
  return value;
}

PolynomialPiece RestToRestMove(double start_s, double duration_s, double distance) {
  static const double kShape[8] = {0, 0, 0, 0, 35, -84, 70, -20};
  PolynomialPiece piece;
  piece.start_s = start_s;
  piece.end_s = start_s + duration_s;
  piece.coefficients.resize(8);
  for (int k = 0; k < 8; ++k)
    piece.coefficients[k] = distance * kShape[k] / std::pow(duration_s, k);
  return piece;
}

void PiecewisePolynomial::Add(PolynomialPiece piece) { pieces_.push_back(std::move(piece)); }

namespace {

// The piece's contribution at t from the right (t in [start, end) is inside) or from the left (t in
// (start, end] is inside).
double Contribution(const PolynomialPiece& p, double t, int order, bool from_left) {
  const bool before = from_left ? t <= p.start_s : t < p.start_s;
  const bool after = from_left ? t > p.end_s : t >= p.end_s;
  if (before) return 0.0;
  if (after) return order == 0 ? PolynomialDerivative(p.coefficients, p.end_s - p.start_s, 0) : 0.0;
  return PolynomialDerivative(p.coefficients, t - p.start_s, order);
}

}  // namespace

double PiecewisePolynomial::Value(double t, int order) const {
  double r = 0.0;
  for (const PolynomialPiece& p : pieces_) r += Contribution(p, t, order, false);
  return r;
}

double PiecewisePolynomial::Jump(double t, int order) const {
  double jump = 0.0;
  for (const PolynomialPiece& p : pieces_)
    jump += Contribution(p, t, order, false) - Contribution(p, t, order, true);
  return jump;
}

int PiecewisePolynomial::degree() const {
  int degree = 0;
  for (const PolynomialPiece& p : pieces_)
    degree = std::max(degree, static_cast<int>(p.coefficients.size()) - 1);
  return degree;
}

std::vector<double> PiecewisePolynomial::Breakpoints() const {
  std::vector<double> points;
  for (const PolynomialPiece& p : pieces_) {
    points.push_back(p.start_s);
    points.push_back(p.end_s);
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  return points;
}

}  // namespace servotune::lti
