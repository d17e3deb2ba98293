#include "differentiator.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "servotune/sdk/lti/state_space.h"

namespace servotune::ilc {
namespace {

// r[k] with the reference at rest outside the trial.
double SampleAtRest(const ReferenceSamples& reference, Eigen::Index k) {
  const Eigen::Index n = reference.rows();
  return reference(std::clamp<Eigen::Index>(k, 0, n - 1), 0);
}

double Binomial(int n, int l) {
  double c = 1.0;
  for (int i = 1; i <= l; ++i) c = c * (n - l + i) / i;
  return c;
}

}  // namespace

Eigen::VectorXd BackwardDifference(const ReferenceSamples& reference, int order,
                                   double sample_time_s) {
  const Eigen::Index samples = reference.rows();
  Eigen::VectorXd psi = Eigen::VectorXd::Zero(samples);
  const double scale = std::pow(sample_time_s, -order);
  // (4.12): (1 - z^-1)^n with the phase compensation z^(n/2) (even n) or (1 + z^-1)/2 z^((n+1)/2)
  // (odd n, the half-sample shift as one sample ahead averaged with the current one).
  const int lead = order / 2 + order % 2;
  for (Eigen::Index k = 0; k < samples; ++k) {
    double sum = 0.0;
    for (int l = 0; l <= order; ++l) {
      const double c = Binomial(order, l) * ((l % 2) ? -1.0 : 1.0);
      if (order % 2 == 0) {
        sum += c * SampleAtRest(reference, k + lead - l);
      } else {
        sum += c * 0.5 *
               (SampleAtRest(reference, k + lead - l) + SampleAtRest(reference, k + lead - 1 - l));
      }
    }
    psi[k] = scale * sum;
  }
  return psi;
}

StatusOr<Eigen::VectorXd> MultirateZohDifference(const ReferenceSamples& reference, int order,
                                                 double sample_time_s) {
  const Eigen::Index samples = reference.rows();
  if (order == 0) return Eigen::VectorXd(reference.col(0));
  if (reference.cols() < order) {
    return InvalidArgument("reference.orders", std::to_string(reference.cols()) +
                                                   ": the multirate ZOH differentiator of order " +
                                                   std::to_string(order) + " needs r .. r^(" +
                                                   std::to_string(order - 1) + ")");
  }
  // (4.24) the ZOH-discretised n-th order integrator and its n-sample lifting (4.23)/(4.25).
  auto chain = lti::IntegratorChainZoh(order, sample_time_s);
  if (!chain.ok()) return chain.status();
  auto lifted = lti::Lift(*chain, order);
  if (!lifted.ok()) return lifted.status();
  // B_nd (n x n) is invertible: the chain is controllable in n steps. n <= 4: invert once.
  const Eigen::MatrixXd b_inverse = lifted->B.partialPivLu().inverse();
  const Eigen::MatrixXd& a_lifted = lifted->A;

  // The state r_bar_n = S_n [r, r', ..., r^(n-1)] (4.30) at sample k; at rest after the trial.
  auto state_at = [&](Eigen::Index k, double* x) {
    for (int m = 0; m < order; ++m) {
      x[m] = k < samples ? reference(k, m) : (m == 0 ? reference(samples - 1, 0) : 0.0);
    }
  };
  Eigen::VectorXd psi(samples);
  double x0[4], x1[4], rhs[4];
  for (Eigen::Index start = 0; start < samples; start += order) {
    // (4.31): u_[i] = B_nd^-1 (x[i+1] - A_nd x[i]) with x[i] = r_bar_n[i], then L_n^-1.
    state_at(start, x0);
    state_at(start + order, x1);
    for (int i = 0; i < order; ++i) {
      rhs[i] = x1[i];
      for (int j = 0; j < order; ++j) rhs[i] -= a_lifted(i, j) * x0[j];
    }
    const Eigen::Index used = std::min<Eigen::Index>(order, samples - start);
    for (Eigen::Index s = 0; s < used; ++s) {
      double u = 0.0;
      for (int i = 0; i < order; ++i) u += b_inverse(s, i) * rhs[i];
      psi[start + s] = u;
    }
  }
  return psi;
}

StatusOr<Eigen::VectorXd> Differentiate(Differentiator kind, const ReferenceSamples& reference,
                                        int order, double sample_time_s) {
  if (order < 0 || order > 4) {
    return InvalidArgument("basis", "order " + std::to_string(order) + " is not in 0..4");
  }
  if (kind == Differentiator::kBackward) return BackwardDifference(reference, order, sample_time_s);
  return MultirateZohDifference(reference, order, sample_time_s);
}

}  // namespace servotune::ilc
