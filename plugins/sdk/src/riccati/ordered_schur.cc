#include "servotune/sdk/riccati/ordered_schur.h"

#include <string>

#include "riccati/lapacke.h"

namespace servotune::riccati {
namespace {

// dgees calls the selector with pointers to the real and imaginary part of each eigenvalue.
lapack_logical InOpenLeftHalfPlane(const double* re, const double* /*im*/) { return *re < 0.0; }
lapack_logical InsideUnitCircle(const double* re, const double* im) {
  return (*re) * (*re) + (*im) * (*im) < 1.0;
}

}  // namespace

StatusOr<OrderedSchur> OrderedRealSchur(const Eigen::MatrixXd& m, SchurRegion region) {
  if (m.rows() != m.cols())
    return InvalidArgument(
        "m", "is " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + ", not square");
  if (!m.allFinite()) return InvalidArgument("m", "has a non-finite entry");
  const lapack_int n = static_cast<lapack_int>(m.rows());
  OrderedSchur out;
  out.t = m;
  out.u.resize(n, n);
  Eigen::VectorXd re(n), im(n);
  lapack_int selected = 0;
  if (n == 0) return out;
  const LAPACK_D_SELECT2 select =
      region == SchurRegion::kOpenLeftHalfPlane ? InOpenLeftHalfPlane : InsideUnitCircle;
  const lapack_int info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'S', select, n, out.t.data(), n,
                                        &selected, re.data(), im.data(), out.u.data(), n);
  if (info < 0) return Status(StatusCode::kInternal, "dgees: argument " + std::to_string(-info));
  if (info > 0 && info <= n)
    return Status(StatusCode::kFailed, "dgees: the QR algorithm did not converge (" +
                                           std::to_string(info) + " eigenvalues not found)");
  if (info == n + 1)
    return Status(StatusCode::kFailed,
                  "dgees: eigenvalues too close to separate while reordering (ill-conditioned)");
  if (info == n + 2)
    return Status(StatusCode::kFailed,
                  "dgees: after reordering, rounding changed which eigenvalues lie in the region "
                  "(an eigenvalue on its boundary to working precision)");
  out.selected = static_cast<int>(selected);
  out.eigenvalues.resize(n);
  for (lapack_int i = 0; i < n; ++i) out.eigenvalues[i] = {re[i], im[i]};
  return out;
}

}  // namespace servotune::riccati
