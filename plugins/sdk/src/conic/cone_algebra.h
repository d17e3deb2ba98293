// The cones of the native interior-point method (native_ipm.cc): the Nesterov-Todd scaling of a
// primal-dual pair and the Jordan algebra of K = R_+^{m_l} x (Q^3)^{m_c}, vectorised over the
// cones of each chunk of the constraint space (constraint_matrix.h). Internal to the sdk.
#pragma once

#include <Eigen/Dense>

#include "conic/constraint_matrix.h"

namespace servotune::conic::internal {

// The NT scaling W of the pair (s, z), W z = W^-1 s = lambda:
//   linear rows:  W = diag(d), d = sqrt(s / z);
//   Q^3 cones:    W = eta Wbar, Wbar = [w0, w1'; w1, I + w1 w1' / (1 + w0)] (symmetric,
//   J-orthogonal,
//                 Wbar^2 = 2 wbar wbar' - J, Wbar^-1 = J Wbar J), J = diag(1, -1, -1),
//                 eta = (s'Js / z'Jz)^(1/4), wbar = (sbar + J zbar) / (2 gamma),
//                 sbar = s / sqrt(s'Js), zbar = z / sqrt(z'Jz), gamma = sqrt((1 + sbar'zbar) / 2).
// (Vandenberghe 2010, section 4; ECOS section 4.) One entry per row / cone, vectorised over cones.
struct NtScaling {
  Eigen::ArrayXd d;                                 // linear rows
  Eigen::ArrayXd eta, w0, w1, w2, inv_one_plus_w0;  // cones
  Eigen::VectorXd lambda;                           // flat: W z
  Eigen::ArrayXd lambda_norm;  // cones: sqrt(lambda' J lambda) = (s'Js z'Jz)^(1/4)

  void Resize(int num_linear, int num_cones, int num_rows) {
    d.resize(num_linear);
    for (Eigen::ArrayXd* a : {&eta, &w0, &w1, &w2, &inv_one_plus_w0, &lambda_norm})
      a->resize(num_cones);
    lambda.resize(num_rows);
  }
};

// sqrt(u'Ju) = sqrt((u0 - |u1|)(u0 + |u1|)) for the cones of a chunk; the factored form keeps the
// relative accuracy when u is close to the boundary of the cone.
template <typename U0, typename U1, typename U2>
auto ConeNorm(const U0& u0, const U1& u1, const U2& u2) {
  return ((u0 - (u1.square() + u2.square()).sqrt()) * (u0 + (u1.square() + u2.square()).sqrt()))
      .sqrt();
}

enum class ScalingPower { kW, kWInverse, kWSquared, kWInverseSquared };

// Computes the scaling of (s, z); false if a point is not strictly inside K.
bool ComputeScaling(const ConstraintMatrix& G, const Eigen::VectorXd& s, const Eigen::VectorXd& z,
                    NtScaling* w);

// out = W^p u for a whole flat vector (out != u).
void Scale(const ConstraintMatrix& G, const NtScaling& w, ScalingPower power,
           const Eigen::VectorXd& u, Eigen::VectorXd* out);

// out = u o v, the Jordan product: u v on linear rows, (u'v, u0 v1 + v0 u1) on cones.
void JordanProduct(const ConstraintMatrix& G, const Eigen::VectorXd& u, const Eigen::VectorXd& v,
                   Eigen::VectorXd* out);

// out = lambda \ d, the solution u of lambda o u = d: d / lambda on linear rows; on cones
//   u0 = (lambda0 d0 - lambda1'd1) / (lambda'J lambda),  u1 = (d1 - u0 lambda1) / lambda0.
void JordanDivide(const ConstraintMatrix& G, const NtScaling& w, const Eigen::VectorXd& d,
                  Eigen::VectorXd* out);

// The largest t with lambda + alpha d in K for alpha < 1/t, i.e. the step to the boundary is 1/t
// (t = 0: no boundary). In the scaled space lambda is mapped to a multiple of e by the J-orthogonal
// "boost" H(lambdabar), so on a cone the condition is e + alpha rho in Q^3 with
//   rho0 = lambdabar'J d / ln,  rho1 = d1 / ln - (rho0 + d0 / ln) / (1 + lambdabar0) lambdabar1,
// and t = |rho1| - rho0 (ECOS section 4.3; closed form, no eigenvalue computation).
double InverseStepToBoundary(const ConstraintMatrix& G, const NtScaling& w,
                             const Eigen::VectorXd& d);

// min{ t : u + t e in K } (negative when u is inside): -u on linear rows, |u1| - u0 on cones.
double DistanceOutsideCone(const ConstraintMatrix& G, const Eigen::VectorXd& u);

// out = W^p u for the rows of one chunk; u and out are (rows x k) blocks (components stacked for
// cone chunks) and must not alias.
template <typename In, typename Out>
void ScaleChunk(const NtScaling& w, const Chunk& chunk, ScalingPower power, const In& u,
                Out&& out) {
  if (chunk.linear != nullptr) {
    const auto d = w.d.segment(chunk.first, chunk.size);
    switch (power) {
      case ScalingPower::kW:
        out.array() = u.array().colwise() * d;
        break;
      case ScalingPower::kWInverse:
        out.array() = u.array().colwise() / d;
        break;
      case ScalingPower::kWSquared:
        out.array() = u.array().colwise() * d.square();
        break;
      case ScalingPower::kWInverseSquared:
        out.array() = u.array().colwise() / d.square();
        break;
    }
    return;
  }
  const int c = chunk.size, f = chunk.first;
  const auto eta = w.eta.segment(f, c);
  const auto w0 = w.w0.segment(f, c), w1 = w.w1.segment(f, c), w2 = w.w2.segment(f, c);
  const auto inv = w.inv_one_plus_w0.segment(f, c);
  for (Eigen::Index j = 0; j < u.cols(); ++j) {
    const auto u0 = u.col(j).segment(0, c).array();
    const auto u1 = u.col(j).segment(c, c).array();
    const auto u2 = u.col(j).segment(2 * c, c).array();
    auto o0 = out.col(j).segment(0, c).array();
    auto o1 = out.col(j).segment(c, c).array();
    auto o2 = out.col(j).segment(2 * c, c).array();
    switch (power) {
      case ScalingPower::kW:  // eta [w0 u0 + w1'u1; u1 + w1 (u0 + w1'u1 / (1 + w0))]
        o0 = eta * (w0 * u0 + w1 * u1 + w2 * u2);
        o1 = eta * (u1 + w1 * (u0 + (w1 * u1 + w2 * u2) * inv));
        o2 = eta * (u2 + w2 * (u0 + (w1 * u1 + w2 * u2) * inv));
        break;
      case ScalingPower::kWInverse:  // (1/eta) [w0 u0 - w1'u1; u1 + w1 (w1'u1 / (1 + w0) - u0)]
        o0 = (w0 * u0 - w1 * u1 - w2 * u2) / eta;
        o1 = (u1 + w1 * ((w1 * u1 + w2 * u2) * inv - u0)) / eta;
        o2 = (u2 + w2 * ((w1 * u1 + w2 * u2) * inv - u0)) / eta;
        break;
      case ScalingPower::kWSquared:  // eta^2 (2 wbar (wbar'u) - J u)
        o0 = eta.square() * (2.0 * w0 * (w0 * u0 + w1 * u1 + w2 * u2) - u0);
        o1 = eta.square() * (2.0 * w1 * (w0 * u0 + w1 * u1 + w2 * u2) + u1);
        o2 = eta.square() * (2.0 * w2 * (w0 * u0 + w1 * u1 + w2 * u2) + u2);
        break;
      case ScalingPower::kWInverseSquared:  // eta^-2 (2 J wbar (wbar'J u) - J u)
        o0 = (2.0 * w0 * (w0 * u0 - w1 * u1 - w2 * u2) - u0) / eta.square();
        o1 = (-2.0 * w1 * (w0 * u0 - w1 * u1 - w2 * u2) + u1) / eta.square();
        o2 = (-2.0 * w2 * (w0 * u0 - w1 * u1 - w2 * u2) + u2) / eta.square();
        break;
    }
  }
}

}  // namespace servotune::conic::internal
