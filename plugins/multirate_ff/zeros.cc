#include "zeros.h"

#include <Eigen/Eigenvalues>
#include <limits>

#include "servotune/sdk/lti/stable_inversion.h"

namespace servotune::multirate_ff {

Eigen::Index DiscreteZeros::Nearest(std::complex<double> z) const {
  Eigen::Index best = 0;
  (zeros.array() - z).abs().minCoeff(&best);
  return best;
}

StatusOr<DiscreteZeros> ComputeDiscreteZeros(const Model& model, double delta,
                                             const Eigen::VectorXcd& continuous_zeros) {
  auto discrete = lti::ZohDiscretize(model.continuous, delta);
  if (!discrete.ok()) return discrete.status();
  auto shifted = lti::ForwardShifted(*discrete);
  if (!shifted.ok()) return shifted.status();
  Eigen::FullPivLU<Eigen::MatrixXd> d(shifted->D);
  if (!d.isInvertible())
    return InvalidArgument("sample_time_s", "C B_d is singular: G~_d has no proper inverse");
  DiscreteZeros out;
  out.shifted = *shifted;
  out.a_cross = shifted->A - shifted->B * d.solve(shifted->C);  // (2.83)
  out.zeros = Eigen::EigenSolver<Eigen::MatrixXd>(out.a_cross, false).eigenvalues();
  out.intrinsic.assign(static_cast<size_t>(out.zeros.size()), false);
  for (Eigen::Index i = 0; i < continuous_zeros.size(); ++i) {
    const std::complex<double> image = std::exp(continuous_zeros[i] * delta);
    Eigen::Index best = -1;
    double distance = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < out.zeros.size(); ++k) {
      if (out.intrinsic[k]) continue;
      if (std::abs(out.zeros[k] - image) < distance) {
        distance = std::abs(out.zeros[k] - image);
        best = k;
      }
    }
    if (best >= 0) out.intrinsic[best] = true;
  }
  return out;
}

}  // namespace servotune::multirate_ff
