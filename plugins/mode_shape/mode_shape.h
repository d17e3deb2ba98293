// The mode_shape plugin's method (DESIGN.md §3.3; H = Hoogendijk et al. 2014, eqs. 11-26):
//
//   1. target modes w_i: given, or the plant resonances that bring the characteristic loci of
//      L = T_y H T_u C inside the circle |1 + lambda| < r;
//   2. per mode, the input mode shape b_i (output side: c_i) as the unit vector of n - 1 angles
//      (23) minimising J = sum_lines sum_k sum_{l>=2} |m_kl|, M = H(j w) T_in,i (21-22), with
//      T_in,i = [b_i, Ker(b_i^T)] (11): a genetic search, then Nelder-Mead;
//   3. the directional notches T_in,i N_i(s) T_in,i^-1 (13-16) tuned together: the shallowest,
//      narrowest SISO notches N_i (14) for which the loci of L = T_y H prod_i(...) T_u C stay
//      outside the circle (H tunes by hand; here an optimisation, see README.md);
//   4. for comparison, the conventional design: one notch per decoupled loop per mode, each loop
//      tuned on its own SISO Nyquist curve (H §5.2), and its loci distance.
//
// Lines: H (22) evaluates J at the single line w_i, H(j w_i) = c_i b_i^T g_i + R with R the
// background of the rigid body and the other modes. Even at w_i exactly (g_i imaginary, R about
// real) the minimiser of J is not b_i: turning Ker(b^T) towards where |R Ker| is smaller pays,
// a bias of the order of (|R| / |c_i b_i^T g_i|)^2 (0.5 deg for the 286.5 Hz mode of the test
// beam), and a grid line beside the peak adds a first-order term. With lines_per_mode = n >= 2
// the n grid lines nearest the peak are used with their mean removed, H(j w_k) - mean_k H: the
// slowly varying background cancels while the resonance, which changes by its own size across
// its half-power band, stays. n = 9 by default (the lines should span about the half-power band
// 2 zeta_i f_i); n = 1 is the paper's single line.
//
// Frequencies in Hz throughout; the FRFs may be continuous-time or sampled data. The notches are
// evaluated as implemented: continuous, or Tustin pre-warped at the notch frequency when a sample
// time is known.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "servotune/sdk/ga/ga.h"
#include "servotune/sdk/ga/nelder_mead.h"
#include "servotune/sdk/plugin_support.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/mode_shape.pb.h"

namespace servotune::mode_shape {

enum class Side { kInput, kOutput };

// (23): b = [prod_{m=1}^{n-1} cos t_m; sin t_{n-1} prod_{m=1}^{n-2} cos t_m; ...; sin t_2 cos t_1;
// sin t_1], a unit vector of n = theta.size() + 1 entries.
Eigen::VectorXd ShapeFromAngles(const Eigen::VectorXd& theta_rad);
// The inverse for a non-zero b, after scaling b to unit length and flipping its sign to b_1 >= 0
// (b and -b are one direction): every angle then lies in [-pi/2, pi/2].
Eigen::VectorXd AnglesFromShape(const Eigen::VectorXd& b);
// (11): T_in = [b, Ker(b^T)] for a unit b, the kernel as columns 2..n of the Householder reflector
// Q = I - 2 v v^T / v^T v, v = b + sign(b_1) e_1 (Q e_1 = -sign(b_1) b): orthonormal, so
// T_in^-1 = T_in^T and the directional notch is T N T^-1 = I + (N - 1) b b^T. The output side's
// T_out (17) is the transpose of the same matrix of c.
Eigen::MatrixXd Transformation(const Eigen::VectorXd& b);

// The lines J uses for a resonance near target_hz: the peak frequency and the n grid indices
// nearest to it (in grid order). The peak: the largest norm_k = ||H(j w_k)||_F within +-2 lines of
// the line nearest target_hz, refined by the vertex of the parabola through log norm over log f at
// it and its neighbours (the notch frequency).
struct ModeLines {
  double peak_hz = 0.0;
  std::vector<int> index;
};
ModeLines SelectLines(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXd& norm, double target_hz,
                      int lines);
// The lines with their mean removed (n >= 2; one line is returned as it is).
std::vector<Eigen::MatrixXcd> RemoveBackground(std::vector<Eigen::MatrixXcd> lines);

// J of (22) summed over a few frequency lines H(j w_k) (n_o x n_i each):
// J = sum_k sum_o sum_{l>=2} |m_ol(j w_k)|. For the output side the
// roles of rows and columns swap: M = T_out H and J sums rows 2..n_o. An evaluation allocates
// nothing (scratch is kept inside: one object per thread).
class ModeShapeCost {
 public:
  ModeShapeCost(const std::vector<Eigen::MatrixXcd>& lines, Side side);
  int size() const { return n_; }  // entries of the shape: n_i (input) or n_o (output)
  // J at the direction of the angles (23) (n - 1 entries).
  double operator()(const Eigen::VectorXd& theta_rad) const;
  // J at a unit vector b (n entries).
  double AtShape(const Eigen::VectorXd& b) const;

 private:
  double AtUnitShape(const double* b) const;
  int n_ = 0;                            // direction entries (columns of the stored lines)
  int rows_ = 0;                         // the other dimension
  std::vector<Eigen::MatrixXcd> lines_;  // rows_ x n_ (the transposes on the output side)
  mutable Eigen::VectorXd b_, v_;
  mutable Eigen::VectorXcd hv_;
};

struct ModeShapeOptions {
  ga::Options ga;  // population 100, generations 20 (H §5.3); the seed
  bool refine = true;
  ga::NelderMeadOptions nelder_mead = DefaultRefinement();
  static ga::NelderMeadOptions DefaultRefinement();
};

struct ModeShapeEstimate {
  Eigen::VectorXd shape;           // unit, first entry >= 0
  Eigen::VectorXd angles_rad;      // (23) of shape, each in [-pi/2, pi/2]
  double cost = 0.0;               // J at shape
  double cost_axis_aligned = 0.0;  // min_j J(e_j)
  int best_axis = 0;
  ga::Summary search;
  bool refined = false;
  ga::NelderMeadSummary refinement;
};

// The GA over the angles in [-pi, pi]^(n-1) (H §4.3), then Nelder-Mead from its best point.
// n = 1 has one direction and needs no search.
ModeShapeEstimate EstimateModeShape(const ModeShapeCost& cost, const ModeShapeOptions& options);

// The whole design: validates the request (errors name the field, e.g. "t_y.data[3]"), then
// fills the result (design.cc). A design whose notches cannot meet the circle has
// outcome.feasible = false and an explanation; the Status is still ok.
Status Design(const v1::ModeShapeRequest& request, v1::ModeShapeResult* result,
              const plugin::Context& context = plugin::Context());

}  // namespace servotune::mode_shape
