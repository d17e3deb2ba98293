// One axis of the peak-filter design (axis_design.h).
#include "axis_design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "servotune/sdk/text.h"

namespace servotune::peak_filter {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kFamilyPerformance = 0;
// The true violation (relative units) an accepted CCP iterate may have.
constexpr double kSlackTolerance = 1e-6;

// The entries of `all` at `index`.
Eigen::ArrayXcd Gather(const Eigen::ArrayXcd& all, const std::vector<int>& index) {
  Eigen::ArrayXcd out(index.size());
  for (size_t i = 0; i < index.size(); ++i) out[i] = all[index[i]];
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// AxisConstraints

StatusOr<AxisConstraints> AxisConstraints::Build(const AxisProblem& p) {
  const Eigen::Index K = p.freq_hz.size();
  auto check = [&](Eigen::Index size, const char* field) -> Status {
    if (size != K) {
      return InvalidArgument(
          field, "has " + std::to_string(size) + " points, the grid " + std::to_string(K));
    }
    return Status::Ok();
  };
  for (const Status& s :
       {check(p.loop.size(), "loop"), check(p.disturbance_abs.size(), "disturbance_abs"),
        check(p.interaction.size(), "interaction"),
        check(p.bases.numerator.offset.size(), "bases.numerator"),
        check(p.bases.denominator.offset.size(), "bases.denominator")}) {
    if (!s.ok()) return s;
  }
  if (K < 2) return InvalidArgument("freq_hz", "needs at least 2 points");

  AxisConstraints c;
  c.grid_size_ = static_cast<int>(K);
  c.beta_ = p.beta;
  c.freq_hz_ = p.freq_hz;
  const Eigen::ArrayXcd& L0 = p.loop;
  const Eigen::ArrayXcd& N0 = p.bases.numerator.offset;
  const Eigen::ArrayXcd& N1 = p.bases.numerator.slope;
  const Eigen::ArrayXcd& D0 = p.bases.denominator.offset;
  const Eigen::ArrayXcd& D1 = p.bases.denominator.slope;
  // The filter frequency: where the second-order polynomial s^2 + w^2 is smallest.
  N0.abs().minCoeff(&c.peak_index_);
  const double sigma = p.circle.sigma, r_m = p.circle.radius;
  const Eigen::ArrayXcd zero = Eigen::ArrayXcd::Zero(K);

  std::vector<int> all(K), band;
  for (int k = 0; k < K; ++k) {
    all[k] = k;
    if (p.interaction[k] > 0) band.push_back(k);
  }
  auto family = [&](std::string name, bool with_alpha, const std::vector<int>& points,
                    const Eigen::ArrayXcd& l0, const Eigen::ArrayXcd& l_rho,
                    const Eigen::ArrayXcd& l_eta, const Eigen::ArrayXcd& r0,
                    const Eigen::ArrayXcd& r_rho, const Eigen::ArrayXcd& r_eta) {
    Family f;
    f.name = std::move(name);
    f.scales_with_alpha = with_alpha;
    f.grid_index = points;
    f.left0 = Gather(l0, points);
    f.left_rho = Gather(l_rho, points);
    f.left_eta = Gather(l_eta, points);
    f.right0 = Gather(r0, points);
    f.right_rho = Gather(r_rho, points);
    f.right_eta = Gather(r_eta, points);
    c.families_.push_back(std::move(f));
  };
  const Eigen::ArrayXcd d = p.disturbance_abs.cast<std::complex<double>>();
  const Eigen::ArrayXcd lambda = p.interaction.cast<std::complex<double>>();
  // (7.23): |alpha d F_d| <= |L0 F_n + F_d|.
  family("performance (7.19)", true, all, d * D0, zero, d * D1, L0 * N0 + D0, L0 * N1, D1);
  // (7.24): r_m |F_d| <= |L0 F_n + sigma F_d|.
  family("circle (7.20)", false, all, r_m * D0, zero, r_m * D1, L0 * N0 + sigma * D0, L0 * N1,
         sigma * D1);
  // (7.25) with (7.17): lambda |L0 F_n| <= |L0 F_n + F_d|, inside the band only.
  family("gershgorin (7.21)", false, band, lambda * L0 * N0, lambda * L0 * N1, zero, L0 * N0 + D0,
         L0 * N1, D1);

  for (const Family& f : c.families_) {
    c.offset_.push_back(c.num_entries_);
    c.num_entries_ += static_cast<int>(f.grid_index.size());
  }
  return c;
}

namespace {

// |left| and |u| of a family at (rho, eta, alpha).
struct Sides {
  Eigen::ArrayXd left, right;
};
Sides Evaluate(const AxisConstraints::Family& f, double rho, double eta, double alpha) {
  const double weight = f.scales_with_alpha ? alpha : 1.0;
  // |z| as sqrt(|z|^2): no over/underflow is possible at these magnitudes, and it is several
  // times faster than hypot.
  return {weight * (f.left0 + rho * f.left_rho + eta * f.left_eta).abs2().sqrt(),
          (f.right0 + rho * f.right_rho + eta * f.right_eta).abs2().sqrt()};
}

}  // namespace

AxisConstraints::Scales AxisConstraints::ScalesAt(double rho, double eta) const {
  Scales scales;
  for (const Family& f : families_) {
    // c_k = |u_k|: the slack s is then a margin relative to the right side.
    Eigen::ArrayXd c = (f.right0 + rho * f.right_rho + eta * f.right_eta).abs2().sqrt();
    const double floor = 1e-12 * (c.size() ? std::max(1e-300, c.maxCoeff()) : 1.0);
    scales.push_back(c.max(floor));
  }
  return scales;
}

double AxisConstraints::TrueSlack(double rho, double eta, double alpha,
                                  const Scales& scales) const {
  double slack = -kInf;
  for (size_t fi = 0; fi < families_.size(); ++fi) {
    const Family& f = families_[fi];
    if (f.grid_index.empty()) continue;
    const Sides s = Evaluate(f, rho, eta, alpha);
    slack = std::max(slack, ((s.left - s.right) / scales[fi]).maxCoeff());
  }
  return slack;
}

std::vector<FamilyMargin> AxisConstraints::Margins(double rho, double eta, double alpha) const {
  std::vector<FamilyMargin> out;
  for (const Family& f : families_) {
    FamilyMargin m;
    m.name = f.name;
    m.margin = kInf;
    if (!f.grid_index.empty()) {
      const Sides s = Evaluate(f, rho, eta, alpha);
      Eigen::Index i = 0;
      m.margin = ((s.right - s.left) / s.right).minCoeff(&i);
      m.index = f.grid_index[i];
      m.freq_hz = freq_hz_[m.index];
    }
    out.push_back(m);
  }
  return out;
}

double AxisConstraints::MaxPerformanceAlpha(double rho, double eta) const {
  const Sides s = Evaluate(families_[kFamilyPerformance], rho, eta, 1.0);
  return (s.left > 0).select(s.right / s.left, kInf).minCoeff();
}

std::vector<int> AxisConstraints::SeedPoints(double rho, double eta, double alpha,
                                             const Scales& scales) const {
  std::vector<int> seeds;
  for (size_t fi = 0; fi < families_.size(); ++fi) {
    const Family& f = families_[fi];
    if (f.grid_index.empty()) continue;
    const Sides s = Evaluate(f, rho, eta, alpha);
    Eigen::Index i = 0;
    ((s.left - s.right) / scales[fi]).maxCoeff(&i);
    seeds.push_back(offset_[fi] + static_cast<int>(i));
    const auto at_peak = std::find(f.grid_index.begin(), f.grid_index.end(), peak_index_);
    if (at_peak != f.grid_index.end())
      seeds.push_back(offset_[fi] + static_cast<int>(at_peak - f.grid_index.begin()));
  }
  return seeds;
}

// ---------------------------------------------------------------------------------------------
// AlphaFeasibility

AlphaFeasibility::AlphaFeasibility(const AxisConstraints& constraints, double alpha,
                                   const Eigen::Vector2d& start, std::vector<int> seed_points)
    : constraints_(constraints),
      alpha_(alpha),
      start_(start),
      scales_(constraints.ScalesAt(start[0], start[1])),
      seeds_(constraints.SeedPoints(start[0], start[1], alpha, scales_)) {
  seeds_.insert(seeds_.end(), seed_points.begin(), seed_points.end());
}

double AlphaFeasibility::StartingSlack() const {
  return std::max(-kSlackFloor, constraints_.TrueSlack(start_[0], start_[1], alpha_, scales_));
}

void AlphaFeasibility::Linearise(const Eigen::VectorXd& x_k) {
  if (!unit_.empty() && x_k[0] == linearised_at_[0] && x_k[1] == linearised_at_[1]) return;
  linearised_at_ = x_k.head<2>();
  unit_.clear();
  for (const AxisConstraints::Family& f : constraints_.families()) {
    // (7.26)-(7.28): |u| >= Re(conj(u_k) u) / |u_k|; store conj(u_k) / |u_k|.
    const Eigen::ArrayXcd u_k = f.right0 + x_k[0] * f.right_rho + x_k[1] * f.right_eta;
    const Eigen::ArrayXd modulus = u_k.abs2().sqrt();
    unit_.push_back((modulus > 0)
                        .select(u_k.conjugate() / modulus.cast<std::complex<double>>(),
                                std::complex<double>(1.0, 0.0)));
  }
}

double AlphaFeasibility::LinearRowsViolation(const Eigen::VectorXd& x) const {
  const double rho = x[0], eta = x[1], s = x[2];
  // (7.22): beta eta <= rho <= 1, eta >= kEtaMin; and the slack's floor.
  return std::max(
      {0.0, constraints_.beta() * eta - rho, rho - 1.0, kEtaMin - eta, -kSlackFloor - s});
}

double AlphaFeasibility::Objective(const Eigen::VectorXd& x) {
  return std::max(x[2], -kSlackFloor + kFloorBand);
}

std::vector<int> AlphaFeasibility::NearlyActive(const Eigen::VectorXd& x, double band) const {
  std::vector<int> entries;
  const auto& families = constraints_.families();
  for (size_t fi = 0; fi < families.size(); ++fi) {
    if (families[fi].grid_index.empty()) continue;
    const Sides sides = Evaluate(families[fi], x[0], x[1], alpha_);
    const Eigen::ArrayXd excess = (sides.left - sides.right) / scales_[fi] - x[2];
    for (Eigen::Index i = 0; i < excess.size(); ++i)
      if (excess[i] >= -band) entries.push_back(constraints_.offset(static_cast<int>(fi)) + i);
  }
  return entries;
}

double AlphaFeasibility::Violation(const Eigen::VectorXd& x) {
  const double cones = constraints_.TrueSlack(x[0], x[1], alpha_, scales_) - x[2];
  return std::max({0.0, cones, LinearRowsViolation(x)});
}

Status AlphaFeasibility::Convexify(const Eigen::VectorXd& x_k, conic::Problem* subproblem) {
  std::vector<int> all(constraints_.num_entries());
  for (int k = 0; k < constraints_.num_entries(); ++k) all[k] = k;
  return ConvexifyOnPoints(x_k, all, subproblem);
}

Status AlphaFeasibility::ConvexifyOnPoints(const Eigen::VectorXd& x_k, std::span<const int> points,
                                           conic::Problem* subproblem) {
  Linearise(x_k);
  subproblem->SetObjective(Eigen::Vector3d(0.0, 0.0, 1.0));  // minimise s
  // (7.22) and s >= -kSlackFloor as rows G x <= h.
  Eigen::MatrixXd G(4, 3);
  G << -1.0, constraints_.beta(), 0.0,  // beta eta - rho <= 0
      1.0, 0.0, 0.0,                    // rho <= 1
      0.0, -1.0, 0.0,                   // -eta <= -kEtaMin
      0.0, 0.0, -1.0;                   // -s <= kSlackFloor
  subproblem->AddLinear("parameters (7.22)", G, Eigen::Vector4d(0.0, 1.0, -kEtaMin, kSlackFloor));

  const auto& families = constraints_.families();
  for (size_t fi = 0; fi < families.size(); ++fi) {
    const AxisConstraints::Family& f = families[fi];
    // `points` (sorted entries) restricted to this family, as positions within it.
    const int begin = constraints_.offset(static_cast<int>(fi));
    const int end = begin + static_cast<int>(f.grid_index.size());
    std::vector<int> entries;
    for (int e : points)
      if (e >= begin && e < end) entries.push_back(e - begin);
    if (entries.empty()) continue;
    const int m = static_cast<int>(entries.size());
    const double weight = f.scales_with_alpha ? alpha_ : 1.0;
    Eigen::VectorXcd a(m);
    Eigen::MatrixXcd A = Eigen::MatrixXcd::Zero(m, 3);
    Eigen::VectorXd b(m);
    Eigen::MatrixXd g(m, 3);
    for (int j = 0; j < m; ++j) {
      const int i = entries[j];
      const double inv_c = 1.0 / scales_[fi][i];
      const std::complex<double> h = unit_[fi][i];
      // (7.26)-(7.28), divided by c_k: |left(x)| / c_k <= Re(conj(h) u(x)) / c_k + s.
      a[j] = weight * inv_c * f.left0[i];
      A(j, 0) = weight * inv_c * f.left_rho[i];
      A(j, 1) = weight * inv_c * f.left_eta[i];
      b[j] = inv_c * (h * f.right0[i]).real();
      g(j, 0) = inv_c * (h * f.right_rho[i]).real();
      g(j, 1) = inv_c * (h * f.right_eta[i]).real();
      g(j, 2) = 1.0;
    }
    subproblem->AddCones(f.name, std::move(a), std::move(A), std::move(b), std::move(g));
  }
  return Status::Ok();
}

void AlphaFeasibility::SubproblemViolation(const Eigen::VectorXd& x_k, const Eigen::VectorXd& x,
                                           Eigen::Ref<Eigen::VectorXd> violation) {
  Linearise(x_k);
  violation.setZero();
  const auto& families = constraints_.families();
  for (size_t fi = 0; fi < families.size(); ++fi) {
    const AxisConstraints::Family& f = families[fi];
    if (f.grid_index.empty()) continue;
    const double weight = f.scales_with_alpha ? alpha_ : 1.0;
    const Eigen::ArrayXd left =
        weight * (f.left0 + x[0] * f.left_rho + x[1] * f.left_eta).abs2().sqrt();
    const Eigen::ArrayXd right =
        (unit_[fi] * (f.right0 + x[0] * f.right_rho + x[1] * f.right_eta)).real();
    violation.segment(constraints_.offset(static_cast<int>(fi)), f.grid_index.size()) =
        ((left - right) / scales_[fi] - x[2]).max(0.0).matrix();
  }
}

// ---------------------------------------------------------------------------------------------
// The bisection

StatusOr<AxisDesign> DesignAxis(const AxisProblem& problem, const AxisOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  StatusOr<AxisConstraints> built = AxisConstraints::Build(problem);
  if (!built.ok()) return built.status();
  const AxisConstraints& constraints = *built;

  ccp::Options ccp_options;
  // A trial that has not reached s < 0 in this many steps counts as infeasible (conservative).
  ccp_options.max_iterations = 12;
  // Stop when s improves by less than max(5 % of |s|, 5e-4): s is a relative margin, near 0 at
  // the threshold, where one percent of alpha moves it by about 1e-2; far from 0 only its sign
  // matters (a trial at s = 0.2 that gains less than 0.01 a step will not reach 0).
  ccp_options.relative_tolerance = 0.05;
  ccp_options.objective_floor = 0.01;
  ccp_options.feasibility_tolerance = kSlackTolerance;
  // rho and eta live in [0, 1]: a radius of 1 leaves every step to the (inner) linearisation;
  // s is not in the trust region.
  ccp_options.trust_region_scale = Eigen::Vector3d(1.0, 1.0, kInf);
  ccp_options.initial_trust_radius = 1.0;
  ccp_options.max_trust_radius = 1.0;
  ccp_options.screening.initial_stride = 100;
  ccp_options.screening.max_points_per_round = 20;
  ccp_options.screening.neighbours = 1;
  ccp_options.screening.violation_tolerance = 1e-8;
  ccp_options.solver.backend = options.backend;
  ccp_options.solver.feasibility_tolerance = 1e-6;
  ccp_options.solver.gap_tolerance = 1e-6;
  if (options.backend == conic::Backend::kIpopt) {
    ccp_options.solver.feasibility_tolerance = 1e-8;
    ccp_options.solver.gap_tolerance = 1e-8;
    ccp_options.solver.max_iterations = 500;
  }

  AxisDesign design;
  std::vector<int> working_set;  // the last trial's, seeding the next one's screening
  ccp::FeasibilityTest test = [&](double alpha,
                                  const Eigen::VectorXd& warm) -> StatusOr<ccp::FeasibilityResult> {
    if (options.keep_going &&
        !options.keep_going(static_cast<int>(design.bisection.size()), alpha)) {
      return Status(StatusCode::kCancelled, "cancelled by request");
    }
    AlphaFeasibility feasibility(constraints, alpha, warm.head<2>(), working_set);
    // Start from the warm (rho, eta) with the smallest s that makes it truly feasible.
    Eigen::VectorXd x(3);
    x << warm[0], warm[1], feasibility.StartingSlack();
    ccp::Summary summary;
    ccp::Solve(ccp_options, feasibility, &x, &summary);
    working_set = feasibility.NearlyActive(x, 0.02);
    if (summary.termination == ccp::Termination::kInvalidInput) {
      return Status(StatusCode::kInternal, "peak filter CCP: " + summary.message);
    }
    BisectionRecord record;
    record.slack = x[2];
    record.rho = x[0];
    record.eta = x[1];
    record.ccp_iterations = summary.iterations;
    record.solver_iterations = summary.solver_iterations;
    if (options.keep_ccp_reports) record.ccp_report = summary.FullReport();
    design.bisection.push_back(record);
    design.solver_iterations += summary.solver_iterations;
    design.solver_time_s += summary.solver_time_s;
    for (const ccp::IterationLog& e : summary.log) design.conic_solves += e.screening_rounds;

    ccp::FeasibilityResult result;
    // s < -kSlackTolerance: the true constraints hold strictly, whatever the solver's accuracy.
    result.feasible = summary.feasible && x[2] < -kSlackTolerance;
    result.x = x.head<2>();
    result.note = Format("s %+.3e  rho %.6g  eta %.6g  (%d CCP iterations)", x[2], x[0], x[1],
                         summary.iterations);
    return result;
  };

  ccp::BisectionOptions bisection;
  bisection.alpha_min = options.alpha_min;
  bisection.alpha_max = options.alpha_max;
  bisection.tolerance = options.tolerance;
  ccp::BisectionSummary summary;
  if (Status s = ccp::Bisect(bisection, test, Eigen::Vector2d(options.rho_init, options.eta_init),
                             &summary);
      !s.ok()) {
    return s;
  }
  for (size_t i = 0; i < summary.steps.size() && i < design.bisection.size(); ++i) {
    design.bisection[i].step = summary.steps[i];
  }
  design.feasible = summary.feasible;
  design.alpha = summary.alpha;
  design.alpha_infeasible = summary.alpha_infeasible;
  if (summary.feasible) {
    design.rho = summary.x[0];
    design.eta = summary.x[1];
    for (auto it = design.bisection.rbegin(); it != design.bisection.rend(); ++it) {
      if (it->step.feasible) {
        design.slack = it->slack;
        break;
      }
    }
  } else if (!design.bisection.empty()) {
    // The closest the CCP came at alpha_min: where the explanation looks.
    design.rho = design.bisection.front().rho;
    design.eta = design.bisection.front().eta;
    design.slack = design.bisection.front().slack;
  }
  design.bisection_summary = std::move(summary);
  design.time_s = Seconds(start);
  return design;
}

}  // namespace servotune::peak_filter
