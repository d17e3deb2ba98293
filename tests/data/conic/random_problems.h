// Random conic problems with known feasibility, shared by tests/unit/conic_native_test.cc and
// tests/bench/conic_bench.cc.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>

#include "servotune/sdk/conic/problem.h"

namespace servotune::conic::testing {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;

class RandomData {
 public:
  explicit RandomData(unsigned seed) : engine_(seed) {}
  double Normal() { return normal_(engine_); }
  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  VectorXd Vector(int n) {
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = Normal();
    return v;
  }
  MatrixXd Matrix(int rows, int cols) {
    MatrixXd m(rows, cols);
    for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = Normal();
    return m;
  }
  MatrixXcd ComplexMatrix(int rows, int cols) {
    MatrixXcd m(rows, cols);
    for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = cd(Normal(), Normal());
    return m;
  }

 private:
  std::mt19937 engine_;
  std::normal_distribution<double> normal_;
};

// G'y for the stacked rows of the problem (linear rows G, cone rows (-g', -Re A, -Im A)).
inline VectorXd TransposeTimes(const Problem& problem, const VectorXd& y_linear,
                               const MatrixXd& y_cones) {
  VectorXd out = VectorXd::Zero(problem.num_variables());
  int row = 0;
  for (const LinearBlock& block : problem.linear_blocks()) {
    out += block.G.transpose() * y_linear.segment(row, block.size());
    row += block.size();
  }
  int cone = 0;
  for (const ConeBlock& block : problem.cone_blocks()) {
    const int m = block.size();
    out -= block.g.transpose() * y_cones.col(0).segment(cone, m);
    out -= block.A.real().transpose() * y_cones.col(1).segment(cone, m);
    out -= block.A.imag().transpose() * y_cones.col(2).segment(cone, m);
    cone += m;
  }
  return out;
}

// h'y.
inline double HDot(const Problem& problem, const VectorXd& y_linear, const MatrixXd& y_cones) {
  double out = 0.0;
  int row = 0;
  for (const LinearBlock& block : problem.linear_blocks()) {
    out += block.h.dot(y_linear.segment(row, block.size()));
    row += block.size();
  }
  int cone = 0;
  for (const ConeBlock& block : problem.cone_blocks()) {
    const int m = block.size();
    out += block.b.dot(y_cones.col(0).segment(cone, m));
    out += block.a.real().dot(y_cones.col(1).segment(cone, m));
    out += block.a.imag().dot(y_cones.col(2).segment(cone, m));
    cone += m;
  }
  return out;
}

struct RandomShape {
  int n;        // variables
  int cones;    // modulus cones
  int linear;   // linear rows
  bool with_g;  // cones with a variable right-hand side
  unsigned seed;
};

// A problem with a strictly feasible primal point x0 (every cone and row slack positive) and a
// strictly feasible dual point z0 (c = -G'z0, z0 inside K), so an optimum exists and is attained.
inline Problem RandomFeasibleProblem(const RandomShape& shape, RandomData* random) {
  const int n = shape.n, m = shape.cones;
  Problem problem(n);
  const VectorXd x0 = random->Vector(n);
  const VectorXcd xc = x0.cast<cd>();
  // Cones split into two blocks, so the model's block handling is exercised.
  const int first = (m + 1) / 2;
  for (int block = 0; block < 2; ++block) {
    const int mb = block == 0 ? first : m - first;
    if (mb == 0) continue;
    const MatrixXcd A = random->ComplexMatrix(mb, n);
    const VectorXcd a = random->ComplexMatrix(mb, 1);
    MatrixXd g = MatrixXd::Zero(mb, n);
    if (shape.with_g) g = 0.3 * random->Matrix(mb, n);
    VectorXd b(mb);
    const Eigen::ArrayXd modulus = (a + A * xc).array().abs();
    for (int j = 0; j < mb; ++j) b[j] = modulus[j] - g.row(j).dot(x0) + random->Uniform(0.1, 2.0);
    problem.AddCones(block == 0 ? "first" : "second", a, A, b, g);
  }
  if (shape.linear > 0) {
    const MatrixXd G = random->Matrix(shape.linear, n);
    VectorXd h = G * x0;
    for (int i = 0; i < shape.linear; ++i) h[i] += random->Uniform(0.1, 2.0);
    problem.AddLinear("rows", G, h);
  }
  // Dual point strictly inside K: linear z > 0, cone t > |(re, im)|.
  VectorXd z_linear(shape.linear);
  for (int i = 0; i < shape.linear; ++i) z_linear[i] = random->Uniform(0.1, 1.0);
  MatrixXd z_cones(m, 3);
  for (int j = 0; j < m; ++j) {
    z_cones(j, 1) = random->Normal();
    z_cones(j, 2) = random->Normal();
    z_cones(j, 0) = std::hypot(z_cones(j, 1), z_cones(j, 2)) + random->Uniform(0.1, 1.0);
  }
  problem.SetObjective(-TransposeTimes(problem, z_linear, z_cones));
  return problem;
}

}  // namespace servotune::conic::testing
