// Static real decoupling (M 1.2.2, B Prop. 6) and the SVD directions of an FRF (B Def. 4).
//
// ALIGN (Kouvaritakis; the step B takes from Maciejowski 1989, Sect. 4.3): the real matrix closest
// to a complex one when every column may first be turned by its own phase,
//   min over real K, theta of sum_i || z_i e^{j theta_i} - k_i ||^2,
// solved column by column in closed form. With z = x + j y and W = [x  y] (n x 2 real),
// Re(z e^{j theta}) = W [cos theta; -sin theta], whose norm is largest along the first right
// singular vector of W: k = sigma_1 u_1 (the first left singular vector scaled), and the residual
// ||Im(z e^{j theta})|| is sigma_2. Each k_i is defined up to its sign (theta_i up to pi); the
// convention here makes the entry of k_i of largest modulus positive. A matrix c A (c complex, A
// real) comes back as |c| A up to the column signs.
//
// Per-column phases suit direction matrices (singular or eigenvector matrices, whose columns each
// carry an arbitrary phase). A plant matrix P(j w0) that a real T_y P T_u is to decouple can only
// lose one phase common to all entries: its real approximation turns the whole matrix by one theta
// (the same closed form with W = [vec x  vec y]).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::mimo {

enum class AlignPhase {
  kPerColumn,  // ALIGN proper: one theta_i per column
  kCommon,     // one theta for the whole matrix
};

struct RealApproximation {
  Eigen::MatrixXd matrix;           // K: column i approximates z_i e^{j theta_i}
  Eigen::VectorXd theta_rad;        // theta_i, the turn applied to column i [rad]
  Eigen::VectorXd column_residual;  // || z_i e^{j theta_i} - k_i || = || Im(z_i e^{j theta_i}) ||
};

// The real approximation of a complex matrix (any size).
RealApproximation Align(const Eigen::MatrixXcd& z, AlignPhase phase = AlignPhase::kPerColumn);

enum class DecouplingMethod {
  // M 1.2.2: G0 = Re(P(j w0) e^{j theta}), the common-phase real approximation, its SVD
  // G0 = U S V^T, T_u = V, T_y = U^T; T_y P T_u = e^{-j theta} (S + j U^T Im(P e^{j theta}) V).
  kRealApproximationSvd,
  // B Prop. 6: the complex SVD P(j w0) = U S V^H gives T_y~ = U^-1 = U^H, T_u~ = V^-H = V, and
  // ALIGN makes them real: T_u = ALIGN(V), T_y = ALIGN(U)^T (each singular pair turned by its own
  // phase).
  kAlignedComplexSvd,
};

struct StaticDecoupling {
  double freq_hz = 0.0;                // the grid frequency used (the one nearest in log f to f0)
  int index = 0;                       // its grid index
  Eigen::MatrixXd t_u;                 // input decoupling, n_in x r
  Eigen::MatrixXd t_y;                 // output decoupling, r x n_out
  Eigen::VectorXd singular_values;     // of the matrix decomposed (G0, or P(j w0) for the B form)
  Eigen::MatrixXd real_approximation;  // G0 = Align(P(j w0), AlignPhase::kCommon).matrix
  Eigen::MatrixXcd decoupled;          // T_y P(j w0) T_u, near diagonal when decoupling works
};

// Static real decoupling of P at f0_hz (> 0, within the grid); r = min(outputs, inputs).
StatusOr<StaticDecoupling> StaticRealDecoupling(
    const frf::Frf& plant, double f0_hz,
    DecouplingMethod method = DecouplingMethod::kRealApproximationSvd);
// The same for one complex matrix.
StaticDecoupling StaticRealDecoupling(
    const Eigen::MatrixXcd& p, DecouplingMethod method = DecouplingMethod::kRealApproximationSvd);

// T_y P T_u at every grid point: the decoupled plant (outputs = T_y rows, inputs = T_u cols).
StatusOr<frf::Frf> Decouple(const frf::Frf& plant, const Eigen::MatrixXd& t_y,
                            const Eigen::MatrixXd& t_u);

// B Def. 4 at every grid point: P(j w_k) = U_k S_k V_k^H, singular values in decreasing order.
struct SvdDirections {
  Eigen::ArrayXd freq_hz;
  Eigen::ArrayXXd singular_values;  // K x min(outputs, inputs)
  std::vector<Eigen::MatrixXcd> u;  // K output directions, outputs x r
  std::vector<Eigen::MatrixXcd> v;  // K input directions, inputs x r
};
StatusOr<SvdDirections> SingularValueDirections(const frf::Frf& plant);

}  // namespace servotune::mimo
