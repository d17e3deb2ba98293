// State tracking every frame: the multirate feedforward of the whole model (M 2.2.3, 3.4.2) and of
// selected modes (additive decomposition, M 2.4.2). u[i] = B^-1 (x^[i+1] - A x^[i]) (2.23, 3.24)
// with B from the input multiplicities (3.18)-(3.23), expanded to the T_u grid (3.21, L^-1).
#include <cmath>
#include <numbers>

#include "feedforward_law.h"
#include "servotune/sdk/lti/multirate.h"
#include "servotune/sdk/text.h"

namespace servotune::multirate_ff {
namespace {

std::string SetText(const std::vector<int>& sigma) {
  std::string text = "(";
  for (size_t l = 0; l < sigma.size(); ++l) text += (l ? ", " : "") + std::to_string(sigma[l]);
  return text + ")";
}

// Tracks x_P = P x with the continuous subsystem `tracked` = (P A P^T, P B, C P^T) (the model
// itself for P = I; the selected modes, which the modal form decouples, otherwise).
StatusOr<FeedforwardLaw> StateTracking(const lti::StateSpace& tracked,
                                       const Eigen::MatrixXd& selection, double delta,
                                       const std::vector<int>& multiplicities,
                                       const std::string& field) {
  auto mr = lti::MultirateInputMatrix(tracked, delta, multiplicities);
  if (!mr.ok()) {
    const Status& s = mr.status();
    return StatusAt(s.code(), field + "." + s.field(), s.message());
  }
  const bool siso = tracked.inputs() == 1;
  // A hold of T_ul must not alias the tracked dynamics (the Nyquist frequency of input l).
  const double fastest = FastestMode(tracked);
  for (int l = 0; l < tracked.inputs(); ++l) {
    if (multiplicities[l] == 0) continue;
    const double hold_s = static_cast<double>(mr->frame_samples / multiplicities[l]) * delta;
    if (fastest >= std::numbers::pi / hold_s) {
      const std::string why =
          "input " + std::to_string(l) + " is held for " + Format("%.6g", hold_s) +
          " s: the mode at " + Format("%.6g", fastest / (2 * std::numbers::pi)) +
          " Hz is not below its Nyquist frequency " + Format("%.6g", 0.5 / hold_s) + " Hz";
      if (siso) return InvalidArgument("sample_time_s", why);
      return InvalidArgument(field + ".multiplicities", SetText(multiplicities) + ": " + why);
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(mr->b);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double sigma_c1 = sv[sv.size() - 1];
  if (!(sigma_c1 > 1e-13 * sv[0])) {
    const std::string why =
        "the multirate input matrix B (3.18) is singular (sigma_c1 = " + Format("%.6g", sigma_c1) +
        "): the model is not controllable from these holds";
    if (siso) return InvalidArgument("sample_time_s", why + " at " + Format("%.6g", delta) + " s");
    return InvalidArgument(field + ".multiplicities", SetText(multiplicities) + ": " + why);
  }
  const Eigen::MatrixXd b_inverse = mr->b.partialPivLu().inverse();
  const Eigen::MatrixXd e = mr->Expansion();
  FeedforwardLaw law;
  law.frame_samples = mr->frame_samples;
  law.next = e * b_inverse * selection;          // (3.25): B^-1 x^[i+1]
  law.now = -e * b_inverse * mr->a * selection;  //         - B^-1 A x^[i]
  law.tracked = selection;
  law.multiplicities = multiplicities;
  law.sigma_c1 = sigma_c1;
  return law;
}

}  // namespace

StatusOr<FeedforwardLaw> MultirateLaw(const Model& model, double delta,
                                      const std::vector<int>& multiplicities,
                                      const std::string& field) {
  auto law =
      StateTracking(model.continuous, Eigen::MatrixXd::Identity(model.states(), model.states()),
                    delta, multiplicities, field);
  if (!law.ok()) return law.status();
  law->kind = "multirate";
  law->description = "full-state tracking every N = " + std::to_string(law->frame_samples) +
                     " samples, multiplicities " + SetText(multiplicities) + " (2.23, 3.24)";
  return law;
}

StatusOr<FeedforwardLaw> AdditiveLaw(const Model& model, double delta,
                                     const std::vector<int>& modes,
                                     const std::vector<int>& multiplicities,
                                     const std::string& field) {
  const std::vector<int> states = model.ModeStates(modes);
  const int nu = static_cast<int>(states.size());
  // (2.70)-(2.78): T_nu T_mu picks the selected modes' states.
  Eigen::MatrixXd selection = Eigen::MatrixXd::Zero(nu, model.states());
  for (int r = 0; r < nu; ++r) selection(r, states[r]) = 1.0;
  const lti::StateSpace& c = model.continuous;
  lti::StateSpace tracked;
  tracked.A = selection * c.A * selection.transpose();
  tracked.B = selection * c.B;
  tracked.C = c.C * selection.transpose();
  tracked.D = Eigen::MatrixXd::Zero(c.outputs(), c.inputs());
  auto law = StateTracking(tracked, selection, delta, multiplicities, field);
  if (!law.ok()) return law.status();
  std::string text;
  for (size_t i = 0; i < modes.size(); ++i) text += (i ? ", " : "") + std::to_string(modes[i]);
  law->kind = "additive";
  law->description = "state tracking of modes {" + text + "} (nu = " + std::to_string(nu) +
                     ") every N = " + std::to_string(law->frame_samples) + " samples (2.81)";
  return law;
}

}  // namespace servotune::multirate_ff
