// One axis of the peak-filter design of M ch. 7 (DESIGN.md §3.1): for the SISO loop L0 = P_ll C_l
// of axis l, the weight alpha |d_l| of the output disturbance (7.12), the circle of the gain and
// phase margins (7.14-7.15) and the interaction index lambda inside the Gershgorin band
// (7.16-7.17), find the largest alpha for which a peak filter F = F_n(rho) / F_d(eta) (7.1) meets
//
//   (7.23)  |alpha d F_d|      <= |L0 F_n + F_d|          (performance, 7.19 times |F_d|)
//   (7.24)  r_m |F_d|          <= |L0 F_n + sigma F_d|    (circle, 7.20)
//   (7.25)  lambda |L0 F_n|    <= |L0 F_n + F_d|          (generalized Gershgorin bands, 7.21)
//   (7.22)  0 <= beta eta <= rho <= 1, and eta >= kEtaMin
//
// at every grid point. F_n and F_d are affine in rho and eta, so every left side is a modulus cone
// and every right side |u(x)| a convex function of x = (rho, eta): the constraints are
// differences of convex functions. For a fixed alpha the concave -|u| is linearised at the iterate
// x_k (7.26-7.28), |u| >= Re(conj(u_k) u) / |u_k| (equality at x_k), which makes each step a
// second-order cone program whose feasible set lies inside the true one. The steps minimise a
// slack s added to every cone in units of a per-point scale (a phase-one problem):
//
//   minimise s  s.t.  (|left_k(x)| - Re(conj(h_k) u_k(x))) / c_k <= s,  (7.22),  s >= -kSlackFloor,
//
// with h_k = u_k(x_k) / |u_k(x_k)| and c_k = |u_k| at the trial's starting point (so s is a
// margin relative to the right side near the answer). Every accepted iterate is truly feasible
// with the margin -s, and s decreases monotonically (ccp::Solve; its trust region, radius 1 in
// rho and eta, only shrinks after a step the solver's accuracy made look worse). alpha is feasible
// when the CCP ends with s < -1e-6 (the CCP's feasibility tolerance); the floor stops a trial far
// inside the feasible set early. A geometric bisection on alpha (ccp::Bisect, warm-started from the
// last feasible point) brackets the threshold to alpha_ng / alpha_ok <= tolerance. The final point
// is the minimax point at alpha_ok: every constraint that limits alpha is within |s| (about 1 %) of
// active.
//
// Speed: the affine pieces of every cone are built once per axis (AxisConstraints); a CCP step
// only re-linearises. Each step's SOCP is solved by screening (ccp/screening.h) over constraint
// entries (family x grid point), starting from every 100th entry, the worst entry of each family,
// the filter frequency and the entries the previous trial left nearly active.
//
// Frequencies in Hz on the grid; F evaluated at s = j 2 pi f (continuous) or as implemented by its
// Tustin biquad at sample_time_s (lti::PeakFilter::AffineBases), so the guarantees hold for the
// filter the controller runs.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "servotune/sdk/ccp/bisection.h"
#include "servotune/sdk/ccp/ccp.h"
#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/status.h"

namespace servotune::peak_filter {

// The data of (7.19)-(7.22) for one axis on a grid of K points.
struct AxisProblem {
  Eigen::ArrayXd freq_hz;          // K [Hz]
  Eigen::ArrayXcd loop;            // L0 = P_ll C_l, K
  Eigen::ArrayXd disturbance_abs;  // |d_l|, K (7.12)
  Eigen::ArrayXd interaction;      // lambda(w_k) inside the Gershgorin band, 0 outside, K
  lti::PeakFilter::Bases bases;    // F_n = offset + rho slope, F_d = offset + eta slope
  mimo::MarginCircle circle;       // centre -sigma, radius r_m
  double beta = 2.0;               // (7.22), > 1
};

struct AxisOptions {
  double alpha_min = 1e5;
  double alpha_max = 1e7;
  double tolerance = 1.01;
  double rho_init = 1e-2;
  double eta_init = 1e-3;
  conic::Backend backend = conic::Backend::kNative;
  bool keep_ccp_reports = true;  // the per-iteration table of every CCP in BisectionRecord
  // Called before every bisection trial (0-based) with its alpha; returning false stops the
  // design with kCancelled. Empty: never stops.
  std::function<bool(int trial, double alpha)> keep_going;
};

// The worst point of one constraint family at (rho, eta, alpha): the smallest relative margin
// (right - left) / right over the grid (< 0: violated) and where.
struct FamilyMargin {
  std::string name;     // "performance (7.19)", "circle (7.20)", "gershgorin (7.21)"
  double margin = 0.0;  // +inf when the family has no point (an empty Gershgorin band)
  double freq_hz = 0.0;
  int index = -1;
};

struct BisectionRecord {
  ccp::BisectionStep step;
  double slack = 0.0;
  double rho = 0.0;
  double eta = 0.0;
  int ccp_iterations = 0;
  int solver_iterations = 0;
  std::string ccp_report;
};

struct AxisDesign {
  bool feasible = false;
  double rho = 0.0;
  double eta = 0.0;
  double alpha = 0.0;             // alpha_ok
  double alpha_infeasible = 0.0;  // alpha_ng
  double slack = 0.0;             // final s
  std::vector<BisectionRecord> bisection;
  ccp::BisectionSummary bisection_summary;  // its FullReport is the bisection table
  int solver_iterations = 0;
  double solver_time_s = 0.0;
  int conic_solves = 0;
  double time_s = 0.0;
};

// The slack's floor: s >= -kSlackFloor.
// Far below the 1 % that alpha_ok is from the threshold, where |s| <= ~0.01: the result is not
// bent by it.
inline constexpr double kSlackFloor = 0.02;
inline constexpr double kFloorBand = 1e-5;
// The smallest filter damping: (7.22) allows eta = 0, which puts the poles of F_d on the j omega
// axis (an undamped, marginally stable filter whose gain at w is infinite). 1e-6 keeps them in the
// open left half-plane while no useful design is near it (eta ~ 1e-2 on the fixtures).
inline constexpr double kEtaMin = 1e-6;

// The constraint families of (7.23)-(7.25) over the grid, built once per axis: for each family
// the affine left side and the affine right side u, on the points where the family is imposed.
// Everything below evaluates them.
class AxisConstraints {
 public:
  // Checks the sizes of `problem`.
  static StatusOr<AxisConstraints> Build(const AxisProblem& problem);

  int grid_size() const { return grid_size_; }
  // The screening works on constraint entries, not grid points: family f's point i is entry
  // offset(f) + i, so a working set holds only the cones that matter (a point where the circle
  // binds does not drag in its performance and Gershgorin cones).
  int num_entries() const { return num_entries_; }
  int offset(int family) const { return offset_[family]; }
  double beta() const { return beta_; }
  // Per family, the scale c_k = |u_k| at (rho, eta) (floored away from 0).
  using Scales = std::vector<Eigen::ArrayXd>;
  Scales ScalesAt(double rho, double eta) const;
  // The largest relative violation max_k (|left_k| - |u_k|) / c_k over every family at (rho, eta,
  // alpha): the smallest s for which x = (rho, eta, s) satisfies the true constraints.
  double TrueSlack(double rho, double eta, double alpha, const Scales& scales) const;
  // Per family, the relative margin (|u| - |left|) / |u| at its worst point.
  std::vector<FamilyMargin> Margins(double rho, double eta, double alpha) const;
  // The largest alpha that (7.19) allows at (rho, eta) fixed: min_k |u_k| / |d_k F_d|.
  double MaxPerformanceAlpha(double rho, double eta) const;
  // Entries worth starting the screening from: each family at the filter frequency and at its
  // worst point at (rho, eta, alpha).
  std::vector<int> SeedPoints(double rho, double eta, double alpha, const Scales& scales) const;

  // The cone data of one family restricted to some of its points (internal to the CCP below).
  struct Family {
    std::string name;
    bool scales_with_alpha = false;  // the left side is alpha times the stored one (7.23)
    std::vector<int> grid_index;     // the grid points where it is imposed
    Eigen::ArrayXcd left0, left_rho, left_eta;
    Eigen::ArrayXcd right0, right_rho, right_eta;
  };
  const std::vector<Family>& families() const { return families_; }

 private:
  int grid_size_ = 0;
  int num_entries_ = 0;
  std::vector<int> offset_;
  double beta_ = 2.0;
  Eigen::ArrayXd freq_hz_;
  int peak_index_ = 0;
  std::vector<Family> families_;
};

// The phase-one CCP of one alpha: x = (rho, eta, s), minimise s (see the top of this file).
class AlphaFeasibility : public ccp::Convexification {
 public:
  // The scales c_k are taken at `start` (rho, eta); the screening starts from the filter
  // frequency, the worst point of each family at `start` and `seed_points`.
  AlphaFeasibility(const AxisConstraints& constraints, double alpha, const Eigen::Vector2d& start,
                   std::vector<int> seed_points = {});
  // The s that makes (start, s) truly feasible: max(TrueSlack, -kSlackFloor).
  double StartingSlack() const;

  int num_variables() const override { return 3; }
  // s, with the values within kFloorBand of the floor taken as equal: a step that ends on the
  // floor within the solver's accuracy is no worse, and the CCP stops there.
  double Objective(const Eigen::VectorXd& x) override;
  double Violation(const Eigen::VectorXd& x) override;
  // The screening's "grid": every constraint entry (AxisConstraints::num_entries).
  int grid_size() const override { return constraints_.num_entries(); }
  Status ConvexifyOnPoints(const Eigen::VectorXd& x_k, std::span<const int> points,
                           conic::Problem* subproblem) override;
  Status Convexify(const Eigen::VectorXd& x_k, conic::Problem* subproblem) override;
  void SubproblemViolation(const Eigen::VectorXd& x_k, const Eigen::VectorXd& x,
                           Eigen::Ref<Eigen::VectorXd> violation) override;
  std::vector<int> SeedPoints(const Eigen::VectorXd&) override { return seeds_; }
  // The entries within `band` of active at x: (|left| - |u|) / c - s >= -band. They seed the next
  // trial's screening.
  std::vector<int> NearlyActive(const Eigen::VectorXd& x, double band) const;

 private:
  // h_k = u_k(x_k) / |u_k(x_k)| of every family, recomputed when x_k changes.
  void Linearise(const Eigen::VectorXd& x_k);
  double LinearRowsViolation(const Eigen::VectorXd& x) const;

  const AxisConstraints& constraints_;
  const double alpha_;
  const Eigen::Vector2d start_;
  const AxisConstraints::Scales scales_;
  std::vector<int> seeds_;
  Eigen::Vector2d linearised_at_{-1.0, -1.0};
  std::vector<Eigen::ArrayXcd> unit_;  // per family, conj(h_k)
};

// The bisection on alpha with a CCP per trial (see the top of this file). An infeasible alpha_min
// is not an error (design.feasible = false).
StatusOr<AxisDesign> DesignAxis(const AxisProblem& problem, const AxisOptions& options);

}  // namespace servotune::peak_filter
