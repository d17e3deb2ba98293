#include "servotune/sdk/riccati/lyapunov.h"

#include <string>

#include "riccati/lapacke.h"

namespace servotune::riccati {
namespace {

lapack_logical SelectNone(const double*, const double*) { return 0; }

}  // namespace

StatusOr<Eigen::MatrixXd> SolveLyapunov(const Eigen::MatrixXd& a, const Eigen::MatrixXd& q) {
  const Eigen::Index n = a.rows();
  if (a.cols() != n || q.rows() != n || q.cols() != n)
    return InvalidArgument("q", "A and Q must be square and of one size");
  if (!a.allFinite() || !q.allFinite())
    return InvalidArgument("a", "A or Q has a non-finite entry");
  if (n == 0) return Eigen::MatrixXd(0, 0);
  Eigen::MatrixXd t = a, u(n, n);
  Eigen::VectorXd re(n), im(n);
  lapack_int sdim = 0;
  const lapack_int ln = static_cast<lapack_int>(n);
  lapack_int info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'N', SelectNone, ln, t.data(), ln, &sdim,
                                  re.data(), im.data(), u.data(), ln);
  if (info != 0)
    return Status(StatusCode::kFailed, "dgees on A failed (info " + std::to_string(info) + ")");
  // T^T Y + Y T = -U^T Q U (Bartels-Stewart).
  Eigen::MatrixXd y = -(u.transpose() * q * u);
  double scale = 1.0;
  info = LAPACKE_dtrsyl(LAPACK_COL_MAJOR, 'T', 'N', 1, ln, ln, t.data(), ln, t.data(), ln, y.data(),
                        ln, &scale);
  if (info < 0) return Status(StatusCode::kInternal, "dtrsyl: argument " + std::to_string(-info));
  if (info == 1)
    return Status(StatusCode::kFailed,
                  "A has eigenvalues lambda_i + lambda_j = 0 to working precision: the Lyapunov "
                  "equation is singular");
  Eigen::MatrixXd x = u * (y / scale) * u.transpose();
  return Eigen::MatrixXd(0.5 * (x + x.transpose()));
}

}  // namespace servotune::riccati
