// The mode_shape plugin's notches (H 13-16, 20): the SISO notch N_i of (14) evaluated on the
// grid, the loop with the directional notches T_i N_i T_i^-1 in it, and the tuning of all notches
// together so the characteristic loci stay outside the circle |1 + lambda| >= r (H tunes by hand;
// here an optimisation, README.md).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <vector>

#include "servotune/sdk/ga/nelder_mead.h"
#include "servotune/sdk/status.h"

namespace servotune::mode_shape {

using Complex = std::complex<double>;

// |z| without std::abs's overflow-safe scaling (hypot): the moduli here are O(1), and the costs
// evaluate it millions of times.
inline double Abs(Complex z) { return std::sqrt(z.real() * z.real() + z.imag() * z.imag()); }

// N(.) of (14) with equal frequencies at every grid point, as N = (P + zeta_num Q) / (P +
// zeta_den Q): continuous P = s^2 + w^2, Q = 2 w s at s = j 2 pi f; discrete (Tustin with the
// constant c pre-warped at w, times (1 + z^-1)^2): P = c^2 (1 - q)^2 + w^2 (1 + q)^2,
// Q = 2 w c (1 - q^2), q = z^-1 = exp(-j 2 pi f T). Affine in the dampings: cheap to re-evaluate.
struct NotchSite {
  double frequency_hz = 0.0;
  Eigen::ArrayXcd p, q;
  Complex At(int k, double zeta_num, double zeta_den) const {
    return (p(k) + zeta_num * q(k)) / (p(k) + zeta_den * q(k));
  }
};

StatusOr<NotchSite> MakeNotchSite(double frequency_hz, const Eigen::ArrayXd& freq_hz,
                                  double sample_time_s);

// The eigenvalues' smallest |1 + lambda| of a square matrix (closed form for 1 x 1 and 2 x 2).
class ReturnDistance {
 public:
  explicit ReturnDistance(int n) : n_(n), solver_(n) {}
  double operator()(const Eigen::MatrixXcd& l);

 private:
  int n_;
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> solver_;
};

// The loop L = A_k D_k B_k at each grid point, D_k = prod_i (I + (N_i - 1) d_i d_i^T): the
// directional notches between A = T_y H and B = T_u C (input side, d = b_i) or between A = T_y
// and B = H T_u C (output side, d = c_i) (H 16, 20).
struct DirectionalLoop {
  std::vector<Eigen::MatrixXcd> a, b;  // r x n_d, n_d x r per grid point
  std::vector<Eigen::VectorXd> directions;
  int r = 0, n_d = 0;

  // L at grid point k with the notch values n[i] at k; scratch ad (r x n_d), ad_d (r) reused.
  void LoopAt(int k, const Complex* n, Eigen::MatrixXcd* ad, Eigen::VectorXcd* ad_d,
              Eigen::MatrixXcd* l) const;
};

// The notch tuning: variables per notch x = (ln zeta_den, ln(zeta_den / zeta_num)), i.e. width
// and depth; cost sum_i [20 log10(zeta_den / zeta_num) + 20 log10(zeta_den / zeta_min)] (depth
// in dB plus width in dB above the narrowest allowed); constraint: distance(k) >= radius at every
// grid point k, where distance(k) = min |1 + lambda(L(j w_k))| for the notch values at k. Solved
// by Nelder-Mead on the exact penalty cost + weight * max(0, radius - min_k distance), on an active
// subset of the grid that grows with the points the full grid finds violated (screening).
struct TunedNotches {
  std::vector<double> zeta_num, zeta_den;
  double min_distance = -std::numeric_limits<double>::infinity();  // on the full grid
  int min_distance_index = -1;
  bool feasible = false;
  ga::NelderMeadSummary summary;
  int rounds = 0;
  int active_points = 0;
};

// distance(k) = min |1 + lambda(L(j w_k))| for the notch values at k.
using DistanceAt = std::function<double(int k, const Complex* notch_values)>;

// The tuning on the grid: `active` the grid points to start from (the screening adds the points
// the full grid of `grid_points` finds violated).
TunedNotches TuneNotches(const std::vector<NotchSite>& sites, const DistanceAt& distance_at,
                         std::vector<int> active, int grid_points, double radius);

}  // namespace servotune::mode_shape
