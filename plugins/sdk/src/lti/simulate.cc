#include "servotune/sdk/lti/simulate.h"

#include <string>

#include "lti/check.h"

namespace servotune::lti {

StatusOr<HeldResponse> SimulateHeld(const StateSpace& continuous, const Eigen::VectorXd& x0,
                                    const Eigen::MatrixXd& input, double sample_time_s,
                                    int substeps) {
  if (substeps < 1)
    return InvalidArgument("substeps", std::to_string(substeps) + " is not at least 1");
  if (input.rows() != continuous.inputs())
    return InvalidArgument("input", std::to_string(input.rows()) + " rows for " +
                                        std::to_string(continuous.inputs()) + " inputs");
  if (x0.size() != continuous.states())
    return InvalidArgument("x0", std::to_string(x0.size()) + " values for " +
                                     std::to_string(continuous.states()) + " states");
  auto fine = ZohDiscretize(continuous, sample_time_s / substeps);
  if (!fine.ok()) return fine.status();
  const Eigen::Index samples = input.cols();
  HeldResponse out;
  out.output.resize(continuous.outputs(), samples * substeps);
  out.state.resize(continuous.states(), samples + 1);
  Eigen::VectorXd x = x0, next(x0.size());
  for (Eigen::Index k = 0; k < samples; ++k) {
    out.state.col(k) = x;
    const Eigen::VectorXd bu = fine->B * input.col(k);
    for (int l = 0; l < substeps; ++l) {
      out.output.col(k * substeps + l).noalias() = fine->C * x + fine->D * input.col(k);
      next.noalias() = fine->A * x + bu;
      x.swap(next);
    }
  }
  out.state.col(samples) = x;
  return out;
}

}  // namespace servotune::lti
