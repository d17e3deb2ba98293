// The conic model (DESIGN.md §4): minimise c'x subject to
//   linear inequalities   G x <= h
//   modulus cones         |a_j + A_j x| <= b_j + g_j' x,   a_j complex, A_j a complex 1 x n row,
// i.e. 3-dimensional second-order cones (b + g'x, Re(a + A x), Im(a + A x)) in Q^3.
// Built once by a plugin, handed to conic::Solve (solver.h). Cones are added in blocks (one block
// per constraint family, e.g. "performance" over all grid points), stored column-major, so building
// a problem with 10^6 cones costs a handful of allocations.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace servotune::conic {

// m cones |a_j + A.row(j) x| <= b_j + g.row(j) x, j = 0..m-1.
struct ConeBlock {
  std::string name;    // the constraint family, for reports ("performance", "circle", ...)
  Eigen::VectorXcd a;  // m
  Eigen::MatrixXcd A;  // m x n
  Eigen::VectorXd b;   // m
  Eigen::MatrixXd g;   // m x n (may be all zero)
  int size() const { return static_cast<int>(a.size()); }
};

// m rows G x <= h.
struct LinearBlock {
  std::string name;
  Eigen::MatrixXd G;  // m x n
  Eigen::VectorXd h;  // m
  int size() const { return static_cast<int>(h.size()); }
};

class Problem {
 public:
  explicit Problem(int num_variables);

  int num_variables() const { return n_; }
  const Eigen::VectorXd& objective() const { return c_; }
  const std::vector<LinearBlock>& linear_blocks() const { return linear_; }
  const std::vector<ConeBlock>& cone_blocks() const { return cones_; }
  int num_linear() const;  // total rows over blocks
  int num_cones() const;   // total cones over blocks

  void SetObjective(const Eigen::VectorXd& c);  // minimise c'x
  // Returns the block index. Sizes are checked (std::invalid_argument names the block and the
  // size).
  int AddLinear(std::string name, Eigen::MatrixXd G, Eigen::VectorXd h);
  int AddCones(std::string name, Eigen::VectorXcd a, Eigen::MatrixXcd A, Eigen::VectorXd b,
               Eigen::MatrixXd g);
  // Convenience: lower <= x <= upper, as linear rows (infinite entries are skipped).
  int AddBounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);

  // Largest constraint violation at x: max over rows of (G x - h)_+ and over cones of
  // (|a + A x| - b - g'x)_+.
  double MaxViolation(const Eigen::VectorXd& x) const;

 private:
  int n_;
  Eigen::VectorXd c_;
  std::vector<LinearBlock> linear_;
  std::vector<ConeBlock> cones_;
};

}  // namespace servotune::conic
