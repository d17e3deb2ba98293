// ToBiquadCascade(StateSpace): a discrete SISO model's poles and zeros grouped into biquads.
#include <cmath>
#include <vector>

#include "lti/check.h"
#include "lti/root_groups.h"
#include "servotune/sdk/lti/biquad.h"

namespace servotune::lti {

StatusOr<BiquadCascade> ToBiquadCascade(const StateSpace& model) {
  if (Status s = model.Validate("model"); !s.ok()) return s;
  if (!model.discrete()) return InvalidArgument("model.sample_time_s", "must be discrete (> 0)");
  if (model.inputs() != 1 || model.outputs() != 1)
    return InvalidArgument("model", "is " + std::to_string(model.outputs()) + " x " +
                                        std::to_string(model.inputs()) + ", not 1 x 1");
  BiquadCascade cascade;
  cascade.sample_time_s = model.sample_time_s;
  const double d = model.D(0, 0);
  cascade.gain = d;
  if (model.states() == 0 || model.B.isZero(0.0) || model.C.isZero(0.0)) return cascade;
  if (d == 0.0)
    return InvalidArgument("D",
                           "is 0: the zeros of a strictly proper model are not eig(A - B C / D)");
  const Eigen::VectorXcd poles = Eigen::EigenSolver<Eigen::MatrixXd>(model.A, false).eigenvalues();
  const Eigen::MatrixXd zero_matrix = model.A - model.B * model.C / d;  // H^-1 has poles there
  const Eigen::VectorXcd zeros =
      Eigen::EigenSolver<Eigen::MatrixXd>(zero_matrix, false).eigenvalues();
  for (const internal::SectionPair& section : internal::PairSections(zeros, poles)) {
    const Biquad b = internal::SectionFromZ(section.numerator, section.denominator);
    if (Status s = b.Validate("section"); !s.ok())
      return Status(StatusCode::kFailed, "a section is not finite: " + s.message());
    cascade.sections.push_back(b);
  }
  return cascade;
}

}  // namespace servotune::lti
