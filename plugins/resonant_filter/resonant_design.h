// The resonant-filter design problem (6.14) as a sequential convexification (ccp/ccp.h). Notation
// as in Mae's thesis ch. 6 and DESIGN.md §3.2; per plant case c and grid point k (both implicit in
// the array expressions):
//
//   w(x)   = 1 + L = (1 + G_p + G_v) + G_p (F_p - 1) + G_v (F_v - 1),  affine in rho,
//   L_p(x) = G_p F_p,
//   F_a - 1 = sum_i rho_a,i,1 b1_i + rho_a,i,2 b2_i  (the basis responses as implemented at T_s).
//
// The problem (6.14), with gamma the inverse worst error (scaled so that gamma = 1 without
// filters):
//   minimise -gamma  s.t.  gamma |d| <= |w|                     (6.14b)
//                          |d| |L_p| / y_p,max <= |w|           (6.14c, the stroke 6.12-6.13)
//                          r_c <= |w|                           (6.14d, r_c = min(1/|w_s|,
//                                                                min|1+G_c|))
//                          Re(conj(1 + G) w) >= 0               (6.4d)
// The right-hand sides |w| are convex in rho, so each constraint is "convex <= concave"; the CCP
// subproblem replaces |w| by its linearisation from below at the iterate x_k,
//   |w| >= Re(u_k w),  u_k = conj(w(x_k)) / |w(x_k)|            (6.15b-d),
// and keeps everything else exact: the stroke's left side is a second-order cone, and the phase
// condition is exact too: |angle(w) - angle(1 + G)| <= pi/2 (the wrapped difference of 6.14e-f) is
// the half-plane Re(conj(1 + G) w) >= 0, linear in rho, so it needs no linearisation. Every
// subproblem point is therefore feasible for (6.14) itself (an inner approximation), and the CCP
// engine checks that on the full grid before accepting a step.
//
// Screening: a grid "point" is one constraint family at one case and frequency, so a convex solve
// carries only the constraints that matter (the objective rows near the error peaks, the stroke
// cones near 250 Hz, the margin rows near the sensitivity peak ...), not whole frequency points.
#pragma once

#include <Eigen/Dense>
#include <span>
#include <vector>

#include "request.h"
#include "servotune/sdk/ccp/ccp.h"
#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/plugin_support.h"

namespace servotune::resonant_filter {

// Responses of the loops at a point x of the parameters.
struct Loops {
  Eigen::ArrayXXcd w;   // 1 + L, K x C
  Eigen::ArrayXXcd lp;  // L_p = G_p F_p
};

class ResonantDesign : public ccp::Convexification {
 public:
  // bases: the filter terms' responses at T_s; stroke_limit y_p,max; modulus_bound r_c per case;
  // error_scale the worst |S d| of the given loops (gamma = 1 without filters). `context` gets
  // progress per CCP iteration and is polled for cancellation.
  ResonantDesign(const LoopData& data, const Settings& settings,
                 const std::vector<lti::ResonantFilter::Basis>& bases, double stroke_limit,
                 const Eigen::ArrayXd& modulus_bound, double error_scale,
                 const plugin::Context& context);

  int num_rho() const { return 2 * n_filters_ * static_cast<int>(actuators_.size()); }
  int num_variables() const override { return num_rho() + 1; }
  int gamma_index() const { return num_rho(); }

  // rho of actuator a (0 = pzt, 1 = vcm) within x, or zeros when it is not designed.
  Eigen::VectorXd Rho(const Eigen::VectorXd& x, int actuator) const;
  // F_a - 1 on the grid.
  Eigen::ArrayXcd FilterMinusOne(const Eigen::VectorXd& x, int actuator) const;
  Loops Evaluate(const Eigen::VectorXd& x) const;

  // f(x) = -gamma_true = -1 / max |e| (scaled): minimised.
  double Objective(const Eigen::VectorXd& x) override;
  // The largest violation of (6.14c-d) and (6.4d), relative to |1 + L|.
  double Violation(const Eigen::VectorXd& x) override;
  int grid_size() const override { return static_cast<int>(families_.size()) * C_ * K_; }
  Status Convexify(const Eigen::VectorXd& x_k, conic::Problem* subproblem) override;
  Status ConvexifyOnPoints(const Eigen::VectorXd& x_k, std::span<const int> points,
                           conic::Problem* subproblem) override;
  void SubproblemViolation(const Eigen::VectorXd& x_k, const Eigen::VectorXd& x,
                           Eigen::Ref<Eigen::VectorXd> violation) override;
  // The points whose constraint is nearly active at x_k: per family and case the local maxima of
  // its tightness (1 = active) above kSeedTightness, and the tightest point. Most of them are the
  // active set of the next subproblem, so screening needs fewer rounds.
  std::vector<int> SeedPoints(const Eigen::VectorXd& x_k) override;

 private:
  enum class Family { kObjective, kStroke, kModulus, kPhase };

  Family FamilyOf(int g) const { return families_[g / (C_ * K_)]; }
  int PointIndex(int family, int c, int k) const { return (family * C_ + c) * K_ + k; }
  // d w / d rho at (k, c): G_p b(k) for the pzt parameters, G_v b(k) for the vcm ones.
  void Coefficients(int k, int c, Eigen::RowVectorXcd* coefficient) const;
  const Loops& Cached(const Eigen::VectorXd& x);
  // u_k = conj(w(x_k)) / |w(x_k)| and |w(x_k)|, once per iterate.
  void Linearise(const Eigen::VectorXd& x_k);

  const LoopData& data_;
  const Settings& settings_;
  const int K_, C_, n_filters_;
  Eigen::MatrixXcd basis_;  // K x 2 n_filters: b1_i, b2_i as implemented at T_s
  Eigen::ArrayXXcd w_given_;
  Eigen::ArrayXXd abs_w_given_, d_scaled_, d_stroke_;
  Eigen::ArrayXd modulus_bound_;  // r_c per case
  std::vector<Family> families_;
  std::vector<int> actuators_;  // 0 = pzt, 1 = vcm, in variable order
  const plugin::Context& context_;

  Eigen::VectorXd cached_x_;
  Loops cached_;
  Eigen::VectorXd lin_x_;
  Eigen::ArrayXXcd lin_u_;
  Eigen::ArrayXXd lin_abs_w_;
  int linearisations_ = 0;
};

}  // namespace servotune::resonant_filter
