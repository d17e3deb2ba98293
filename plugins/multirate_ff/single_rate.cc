// The single-rate feedforward by stable inversion, M (2.8)-(2.17) / (3.8)-(3.9).
#include <Eigen/Eigenvalues>

#include "feedforward_law.h"
#include "servotune/sdk/lti/stable_inversion.h"
#include "servotune/sdk/text.h"

namespace servotune::multirate_ff {

StatusOr<FeedforwardLaw> SingleRateLaw(const Model& model, double delta) {
  auto discrete = lti::ZohDiscretize(model.continuous, delta);  // (2.4)
  if (!discrete.ok()) return discrete.status();
  auto shifted = lti::ForwardShifted(*discrete);  // (2.8)-(2.9)
  if (!shifted.ok()) return shifted.status();
  auto inverse = lti::Inverse(*shifted);  // (2.12)
  if (!inverse.ok()) {
    return InvalidArgument("sample_time_s", "C B_d is singular at " + Format("%.17g", delta) +
                                                " s: the single-rate inverse (2.12) needs it");
  }
  FeedforwardLaw law;
  law.kind = "single_rate";
  law.description = "u[k] = G~_d^-1 r[k+1] (2.11), stable inversion (2.13-2.17)";
  law.frame_samples = 1;
  law.next = model.continuous.C;  // r[k+1] = C x^((k+1) delta)
  law.now = Eigen::MatrixXd::Zero(model.continuous.C.rows(), model.states());
  law.filter = *inverse;
  law.tracked = model.continuous.C;
  law.controller_poles = Eigen::EigenSolver<Eigen::MatrixXd>(inverse->A, false).eigenvalues();
  return law;
}

}  // namespace servotune::multirate_ff
