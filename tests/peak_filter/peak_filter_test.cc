// The peak_filter plugin (DESIGN.md §3.1, M ch. 7) on the simulated 6-DOF scan stage of
// clients/sim/make_scan_stage.py. Every acceptance figure is recomputed here from the request and
// the returned parameters, not through the plugin's code path: the filter from its biquad (and from
// an own Tustin formula), the closed loops by 6 x 6 solves per frequency, lambda by the eigenvalues
// of |P_lm / P_mm|, the circle from (7.14)-(7.15).
#include "peak_filter.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <tuple>

#include "axis_design.h"
#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/mimo/margins.h"

namespace servotune {
namespace {

using Complex = std::complex<double>;
const std::string kData = PEAK_FILTER_DATA;
const std::string kCli = std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune";
constexpr double kPi = 3.14159265358979323846;

v1::PeakFilterRequest Load(const std::string& name) {
  v1::PeakFilterRequest request;
  const Status s = ReadJsonFile(kData + "/" + name, &request);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return request;
}

// The request's data as plain complex arrays, per grid point.
struct Stage {
  int n = 0, K = 0;
  Eigen::ArrayXd f;
  std::vector<Eigen::MatrixXcd> P, C;  // C diagonal
  std::vector<Eigen::VectorXcd> e, d;  // d = (I + P C) e (7.10)
};

Eigen::MatrixXcd At(const v1::FrequencyResponse& r, int k) {
  const int o = static_cast<int>(r.outputs()), i = static_cast<int>(r.inputs());
  Eigen::MatrixXcd m(o, i);
  for (int a = 0; a < o; ++a)
    for (int b = 0; b < i; ++b) {
      const int at = (k * o + a) * i + b;
      m(a, b) = Complex(r.re(at), r.im(at));
    }
  return m;
}

Stage ReadStage(const v1::PeakFilterRequest& r) {
  Stage s;
  s.n = static_cast<int>(r.plant().outputs());
  s.K = r.plant().freq_hz_size();
  s.f = Eigen::Map<const Eigen::ArrayXd>(r.plant().freq_hz().data(), s.K);
  for (int k = 0; k < s.K; ++k) {
    s.P.push_back(At(r.plant(), k));
    s.C.push_back(At(r.controller(), k).diagonal().asDiagonal());
    s.e.push_back(At(r.error_spectrum(), k).col(0));
    s.d.push_back((Eigen::MatrixXcd::Identity(s.n, s.n) + s.P[k] * s.C[k]) * s.e[k]);
  }
  return s;
}

// The returned discrete filter at z = exp(j 2 pi f T).
Eigen::ArrayXcd BiquadResponse(const v1::DiscreteFilter& filter, const Eigen::ArrayXd& f) {
  Eigen::ArrayXcd h(f.size());
  for (int k = 0; k < f.size(); ++k) {
    const Complex q = std::exp(Complex(0, -2 * kPi * f[k] * filter.sample_time_s()));
    Complex v = filter.gain();
    for (const auto& s : filter.sections())
      v *= (s.b0() + q * (s.b1() + q * s.b2())) / (1.0 + q * (s.a1() + q * s.a2()));
    h[k] = v;
  }
  return h;
}

// (7.1) as implemented at T by Tustin pre-warped at w: s = j Omega, Omega = w tan(pi f T) /
// tan(w T / 2); T = 0: Omega = 2 pi f.
Eigen::ArrayXcd PeakResponse(double f0, double rho, double eta, double T, const Eigen::ArrayXd& f) {
  const double w = 2 * kPi * f0;
  Eigen::ArrayXcd h(f.size());
  for (int k = 0; k < f.size(); ++k) {
    const double omega =
        T > 0 ? w * std::tan(kPi * f[k] * T) / std::tan(w * T / 2) : 2 * kPi * f[k];
    const Complex s(0, omega);
    h[k] = (s * s + 2 * rho * w * s + w * w) / (s * s + 2 * eta * w * s + w * w);
  }
  return h;
}

double PerronRoot(const Eigen::MatrixXcd& p) {
  const int n = static_cast<int>(p.rows());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  for (int l = 0; l < n; ++l)
    for (int j = 0; j < n; ++j)
      if (l != j) m(l, j) = std::abs(p(l, j) / p(j, j));  // (7.16)
  return Eigen::EigenSolver<Eigen::MatrixXd>(m).eigenvalues().cwiseAbs().maxCoeff();
}

// The first gain crossover of a loop, interpolated in log|L| over log f.
double Crossover(const Eigen::ArrayXd& f, const Eigen::ArrayXcd& loop) {
  for (int k = 0; k + 1 < f.size(); ++k) {
    const double a = std::log(std::abs(loop[k])), b = std::log(std::abs(loop[k + 1]));
    if ((a >= 0) != (b >= 0)) {
      return std::exp(std::log(f[k]) + (0 - a) / (b - a) * (std::log(f[k + 1]) - std::log(f[k])));
    }
  }
  return 0;
}

double Rms(const Eigen::ArrayXd& f, const Eigen::ArrayXd& power) {
  double sum = 0;
  for (int k = 0; k + 1 < f.size(); ++k) sum += 0.5 * (f[k + 1] - f[k]) * (power[k] + power[k + 1]);
  return std::sqrt(sum);
}

struct Checked {
  double circle_activity = 1, gershgorin_activity = 1;  // min relative margins (right-left)/right
  double alpha_initial_fixed = 0;
  double s_peak_db_before = 0, s_peak_db_after = 0;
};

// (7.19)-(7.22) at every grid point for the returned alpha, recomputed from the request.
Checked CheckAxis(const v1::PeakFilterRequest& request, const Stage& s,
                  const v1::PeakFilterAxis& axis, double gm_db = 4, double pm_deg = 20,
                  double beta = 2, double band_lower = 0.5, double band_upper = 2) {
  Checked out;
  const int l = static_cast<int>(axis.axis());
  const double T = request.sample_time_s();
  const double rho = axis.rho(), eta = axis.eta(), alpha = axis.alpha();
  EXPECT_LE(beta * eta, rho * (1 + 1e-9)) << axis.name();  // (7.22)
  EXPECT_LE(rho, 1 + 1e-12);
  EXPECT_GE(eta, 0);
  const Eigen::ArrayXcd F = PeakResponse(axis.frequency_hz(), rho, eta, T, s.f);
  if (T > 0) {
    const Eigen::ArrayXcd biquad = BiquadResponse(axis.filter().discrete(), s.f);
    EXPECT_LT(((biquad - F).abs() / F.abs()).maxCoeff(), 1e-8) << axis.name();
  }
  // (7.14)-(7.15).
  const double g = std::pow(10, gm_db / 20), phi = pm_deg * kPi / 180;
  const double sigma = (g * g - 1) / (2 * g * (g * std::cos(phi) - 1));
  const double r_m =
      ((g - 1) * (g - 1) + 2 * g * (1 - std::cos(phi))) / (2 * g * (g * std::cos(phi) - 1));
  Eigen::ArrayXcd L0(s.K);
  for (int k = 0; k < s.K; ++k) L0[k] = s.P[k](l, l) * s.C[k](l, l);
  const double fc = Crossover(s.f, L0);
  EXPECT_NEAR(axis.crossover_hz(), fc, 1e-9 * fc);
  const double rho0 = request.rho_init() != 0 ? request.rho_init() : 1e-2;  // the defaults
  const double eta0 = request.eta_init() != 0 ? request.eta_init() : 1e-3;
  const Eigen::ArrayXcd F0 = PeakResponse(axis.frequency_hz(), rho0, eta0, T, s.f);
  out.alpha_initial_fixed = std::numeric_limits<double>::infinity();
  bool initial_robust = true;
  for (int k = 0; k < s.K; ++k) {
    const Complex L = L0[k] * F[k];
    const double d = std::abs(s.d[k](l));
    // (7.19): alpha |d| |S_w| <= 1, i.e. alpha |d F_d| <= |L0 F_n + F_d|.
    EXPECT_LE(alpha * d, std::abs(1.0 + L) * (1 + 1e-9)) << axis.name() << " k " << k;
    // (7.20).
    EXPECT_GE(std::abs(L + sigma), r_m * (1 - 1e-9)) << axis.name() << " k " << k;
    out.circle_activity = std::min(out.circle_activity, 1 - r_m / std::abs(L + sigma));
    if (s.f[k] >= band_lower * fc && s.f[k] < band_upper * fc) {
      const double lambda = PerronRoot(s.P[k]);
      // (7.21) with (7.17): lambda |L| <= |1 + L|.
      EXPECT_LE(lambda * std::abs(L), std::abs(1.0 + L) * (1 + 1e-9)) << axis.name() << " k " << k;
      out.gershgorin_activity =
          std::min(out.gershgorin_activity, 1 - lambda * std::abs(L) / std::abs(1.0 + L));
      initial_robust =
          initial_robust && lambda * std::abs(L0[k] * F0[k]) <= std::abs(1.0 + L0[k] * F0[k]);
    }
    initial_robust = initial_robust && std::abs(L0[k] * F0[k] + sigma) >= r_m;
    if (d > 0)
      out.alpha_initial_fixed =
          std::min(out.alpha_initial_fixed, std::abs(1.0 + L0[k] * F0[k]) / d);
  }
  if (!initial_robust) out.alpha_initial_fixed = 0;
  return out;
}

// S = (I + P C F)^-1 and e_w = S_w (I + P C) e (7.29) with the filters of `result`.
struct ClosedLoops {
  std::vector<Eigen::MatrixXcd> S0, Sw;
  std::vector<Eigen::VectorXcd> ew;
  double loci_after = 1e300;
};
ClosedLoops Close(const v1::PeakFilterRequest& request, const Stage& s,
                  const v1::PeakFilterResult& result) {
  std::vector<Eigen::ArrayXcd> F(s.n, Eigen::ArrayXcd::Ones(s.K));
  for (const auto& a : result.axes())
    if (a.feasible())
      F[a.axis()] = PeakResponse(a.frequency_hz(), a.rho(), a.eta(), request.sample_time_s(), s.f);
  ClosedLoops c;
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(s.n, s.n);
  for (int k = 0; k < s.K; ++k) {
    Eigen::VectorXcd fk(s.n);
    for (int l = 0; l < s.n; ++l) fk[l] = F[l][k];
    const Eigen::MatrixXcd Lw = s.P[k] * s.C[k] * fk.asDiagonal();
    c.S0.push_back((I + s.P[k] * s.C[k]).inverse());
    c.Sw.push_back((I + Lw).inverse());
    c.ew.push_back(c.Sw.back() * s.d[k]);
    const Eigen::VectorXcd lambda = Eigen::ComplexEigenSolver<Eigen::MatrixXcd>(Lw).eigenvalues();
    c.loci_after = std::min(c.loci_after, (lambda.array() + 1.0).abs().minCoeff());
  }
  return c;
}

// The line of `report` for axis `name` ("  <name padded to 8> f ...").
std::string ReportLine(const std::string& report, const std::string& name) {
  std::string head = "  " + name;
  head.resize(std::max<size_t>(head.size(), 10), ' ');
  head += " f ";
  const size_t at = report.find(head);
  if (at == std::string::npos) return "";
  return report.substr(at, report.find('\n', at) - at);
}

// The line of axis `name` and the indented lines below it.
std::string ReportBlock(const std::string& report, const std::string& name) {
  const std::string line = ReportLine(report, name);
  size_t at = report.find(line), end = at + line.size();
  if (line.empty() || at == std::string::npos) return "";
  while (end + 12 < report.size() && report.compare(end, 12, "\n           ") == 0)
    end = report.find('\n', end + 1);
  return report.substr(at, end - at);
}

// The gain margins of a SISO loop on either side of -1, found on the grid independently of
// mimo::SisoMargins: where the principal arg L passes -180 deg (a sign change of Im L with Re L
// < 0), |L| interpolated linearly in the phase angle; upper = min -20 log10|L| over the crossings
// with |L| < 1, lower = min 20 log10|L| over those with |L| > 1 (+inf without).
struct SidedMargins {
  double upper_db = std::numeric_limits<double>::infinity();
  double lower_db = std::numeric_limits<double>::infinity();
};
SidedMargins SidedGainMargins(const Eigen::ArrayXd& f, const Eigen::ArrayXcd& L) {
  SidedMargins m;
  for (int k = 0; k + 1 < f.size(); ++k) {
    const Complex a = L[k], b = L[k + 1];
    if (a.real() >= 0 || b.real() >= 0 || (a.imag() >= 0) == (b.imag() >= 0)) continue;
    // The phases about -180 deg on a continuous branch: arg(-L) near 0.
    const double pa = std::arg(-a), pb = std::arg(-b);
    const double t = pa / (pa - pb);
    const double gain_db = 20 * std::log10(std::abs(a)) +
                           t * (20 * std::log10(std::abs(b)) - 20 * std::log10(std::abs(a)));
    if (gain_db < 0) m.upper_db = std::min(m.upper_db, -gain_db);
    if (gain_db > 0) m.lower_db = std::min(m.lower_db, gain_db);
  }
  (void)f;
  return m;
}

// A small SISO problem of its own: L0 = k (1 + s / w_z) / (s^2 (1 + s / w_p)), |d| a line at
// 6.5 Hz, lambda = 0.3 in [10, 40) Hz.
peak_filter::AxisProblem SmallProblem() {
  peak_filter::AxisProblem p;
  p.freq_hz = Eigen::ArrayXd::LinSpaced(400, 0.0, 2.7).unaryExpr([](double e) {
    return std::pow(10.0, e);
  });
  const Eigen::ArrayXcd s = Complex(0, 2 * kPi) * p.freq_hz;
  const double wz = 2 * kPi * 8, wp = 2 * kPi * 60;
  p.loop = 4e4 * (1.0 + s / wz) / (s * s * (1.0 + s / wp));
  const double w0 = 2 * kPi * 6.5;
  p.disturbance_abs = (1e-4 * 2 * 0.03 * w0 * s / (s * s + 2 * 0.03 * w0 * s + w0 * w0)).abs();
  p.interaction =
      (p.freq_hz >= 10 && p.freq_hz < 40).select(Eigen::ArrayXd::Constant(400, 0.3), 0.0);
  p.bases = *lti::PeakFilter::AffineBases(6.5, p.freq_hz, 0.0);
  p.circle = *mimo::MarginCircleFrom(4.0, 20.0);
  p.beta = 2.0;
  return p;
}

// (7.26)-(7.28): Re(conj(u_k) u) / |u_k| <= |u| with equality at x_k, so the linearised
// constraints are an inner approximation, tight at the iterate; and the conic subproblem holds
// exactly the linearised cones.
TEST(AxisDesign, TheLinearisationIsAnInnerApproximationTightAtTheIterate) {
  const peak_filter::AxisProblem problem = SmallProblem();
  const auto constraints = peak_filter::AxisConstraints::Build(problem);
  ASSERT_TRUE(constraints.ok()) << constraints.status().ToString();
  const double alpha = 3e6;  // above the threshold: some cones are violated
  peak_filter::AlphaFeasibility feasibility(*constraints, alpha, Eigen::Vector2d(0.02, 0.004));
  const auto scales = constraints->ScalesAt(0.02, 0.004);
  std::srand(5);
  auto uniform = [](double lo, double hi) { return lo + (hi - lo) * std::rand() / RAND_MAX; };
  Eigen::VectorXd violation(constraints->num_entries());
  bool any_violated = false;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd x_k(3), x(3);
    x_k << uniform(0.01, 0.9), uniform(0.001, 0.005), 0.0;
    x << uniform(0.01, 0.9), uniform(0.001, 0.005), -10.0;  // s = -10: every excess shows
    // The largest linearised relative excess at x, against the true one.
    feasibility.SubproblemViolation(x_k, x, violation);
    const double linearised = violation.maxCoeff() - 10.0;
    const double truth = constraints->TrueSlack(x[0], x[1], alpha, scales);
    EXPECT_GE(linearised, truth - 1e-12) << trial;
    Eigen::VectorXd at_k = x_k;
    at_k[2] = -10.0;
    feasibility.SubproblemViolation(x_k, at_k, violation);
    EXPECT_NEAR(violation.maxCoeff() - 10.0, constraints->TrueSlack(x_k[0], x_k[1], alpha, scales),
                1e-12);
    // The subproblem on every entry: its largest cone violation is the same number (x satisfies
    // its linear rows: eta <= rho / 2 (7.22), s on the floor).
    conic::Problem subproblem(3);
    ASSERT_TRUE(feasibility.Convexify(x_k, &subproblem).ok());
    x[1] = std::min(x[1], x[0] / 2);
    x[2] = -peak_filter::kSlackFloor;
    feasibility.SubproblemViolation(x_k, x, violation);
    EXPECT_NEAR(subproblem.MaxViolation(x), violation.maxCoeff(),
                1e-12 + 1e-9 * violation.maxCoeff());
    any_violated = any_violated || violation.maxCoeff() > 0;
  }
  EXPECT_TRUE(any_violated);  // the comparison above was not only 0 = 0
}

// The bisection on the small problem against a brute-force search over (rho, eta).
TEST(AxisDesign, TheBisectionBracketsTheBruteForceOptimum) {
  const peak_filter::AxisProblem p = SmallProblem();
  peak_filter::AxisOptions options;
  options.alpha_min = 1e3;
  options.alpha_max = 1e7;
  const auto design = peak_filter::DesignAxis(p, options);
  ASSERT_TRUE(design.ok()) << design.status().ToString();
  ASSERT_TRUE(design->feasible);
  EXPECT_LE(design->alpha_infeasible / design->alpha, 1.01);
  double best = 0;
  for (int i = 0; i < 150; ++i) {
    const double rho = 0.005 + 0.995 * i / 149;
    for (int j = 1; j <= 100; ++j) {
      const double eta = rho / 2 * j / 100;
      const Eigen::ArrayXcd L = p.loop * PeakResponse(6.5, rho, eta, 0, p.freq_hz);
      if (((L + p.circle.sigma).abs() < p.circle.radius).any()) continue;
      if ((p.interaction * L.abs() > (1.0 + L).abs()).any()) continue;
      best = std::max(best, ((1.0 + L).abs() / p.disturbance_abs).minCoeff());
    }
  }
  EXPECT_GT(best, 0);
  EXPECT_LE(best, design->alpha_infeasible);
  EXPECT_GE(design->alpha, best / 1.01 / 1.01);  // the grid search is itself ~1 % coarse
  std::cout << "small problem: alpha " << design->alpha << " (ng " << design->alpha_infeasible
            << "), brute force " << best << ", rho " << design->rho << ", eta " << design->eta
            << "\n";
}

TEST(PeakFilter, XAxisDesignMeetsTheAcceptance) {
  const v1::PeakFilterRequest request = Load("peak_filter_request.json");
  v1::PeakFilterResult result;
  const Status status = peak_filter::DesignPeakFilters(request, &result);
  ASSERT_TRUE(status.ok()) << status.ToString();
  ASSERT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
  ASSERT_EQ(result.axes_size(), 1);
  const v1::PeakFilterAxis& x = result.axes(0);
  EXPECT_EQ(x.axis(), 0u);
  EXPECT_NEAR(x.frequency_hz(), 6.54, 0.05);  // the largest peak of the scan error
  const Stage stage = ReadStage(request);
  const Checked checked = CheckAxis(request, stage, x);
  // Better than the initial filter held fixed (computed here, and as the plugin reports it).
  EXPECT_GT(checked.alpha_initial_fixed, 0);
  EXPECT_NEAR(x.alpha_initial_filter(), checked.alpha_initial_fixed,
              1e-9 * checked.alpha_initial_fixed);
  EXPECT_GT(x.alpha(), checked.alpha_initial_fixed);
  // Not needlessly conservative: the Gershgorin bands limit the design (within 1 % of active).
  // The circle does not here: it keeps ~17 % of margin, and limits the design once the band is
  // removed (TheGershgorinBandLimitsTheXDesign, TheXLoopAloneIsLimitedByTheCircle); both are
  // within 1 % of active on the balanced stage (TheBalancedStageHasBothConstraintsActive).
  EXPECT_LE(checked.gershgorin_activity, 0.01);
  // |S_xx| at the peak, from the MIMO closed loops.
  const ClosedLoops loops = Close(request, stage, result);
  int k_peak = 0;
  (stage.f - x.frequency_hz()).abs().minCoeff(&k_peak);
  const double before_db = 20 * std::log10(std::abs(loops.S0[k_peak](0, 0)));
  const double after_db = 20 * std::log10(std::abs(loops.Sw[k_peak](0, 0)));
  EXPECT_LE(after_db - before_db, -5.0);
  EXPECT_NEAR(x.sensitivity_at_peak_db_before(), before_db, 1e-8);
  EXPECT_NEAR(x.sensitivity_at_peak_db_after(), after_db, 1e-8);
  // The scan-error RMS (7.29).
  Eigen::ArrayXd p0(stage.K), pw(stage.K);
  for (int k = 0; k < stage.K; ++k) {
    p0[k] = std::norm(stage.e[k](0));
    pw[k] = std::norm(loops.ew[k](0));
  }
  const double rms0 = Rms(stage.f, p0), rmsw = Rms(stage.f, pw);
  EXPECT_LT(rmsw, rms0);
  EXPECT_NEAR(x.rms_error_before(), rms0, 1e-9 * rms0);
  EXPECT_NEAR(x.rms_error_after(), rmsw, 1e-9 * rms0);
  EXPECT_NEAR(result.loci_distance_after(), loops.loci_after, 1e-9);
  EXPECT_GT(loops.loci_after, 0);
  std::cout << "x axis: f " << x.frequency_hz() << " Hz, rho " << x.rho() << ", eta " << x.eta()
            << ", alpha " << x.alpha() << " (initial filter fixed " << checked.alpha_initial_fixed
            << "), |S_xx| at f " << before_db << " -> " << after_db << " dB, RMS " << rms0 << " -> "
            << rmsw << ", activity circle " << checked.circle_activity << " gershgorin "
            << checked.gershgorin_activity << ", " << 1e3 * x.time_s() << " ms\n";
}

// The balanced variant of the x request (make_scan_stage.py, COUPLING_SCALE_BALANCED): the same
// stage with the thrust lever arms scaled to where the circle (7.20) and the Gershgorin (7.21)
// bounds of the x design meet (found by bisection on the scale, find_balanced_coupling.py). The
// acceptance's "not needlessly conservative" with both constraints mattering: (7.19)-(7.22) hold
// at every grid point for the returned alpha, recomputed here, and BOTH the circle and the
// Gershgorin condition are within 1 % of active somewhere.
TEST(PeakFilter, TheBalancedStageHasBothConstraintsActive) {
  const v1::PeakFilterRequest request = Load("peak_filter_request_balanced.json");
  ASSERT_NE(request.plant().name().find("balanced"), std::string::npos) << request.plant().name();
  v1::PeakFilterResult result;
  const Status status = peak_filter::DesignPeakFilters(request, &result);
  ASSERT_TRUE(status.ok()) << status.ToString();
  ASSERT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
  ASSERT_EQ(result.axes_size(), 1);
  const v1::PeakFilterAxis& x = result.axes(0);
  EXPECT_EQ(x.axis(), 0u);
  EXPECT_NEAR(x.frequency_hz(), 6.54, 0.05);
  const Stage stage = ReadStage(request);
  const Checked checked = CheckAxis(request, stage, x);
  EXPECT_LE(checked.circle_activity, 0.01);
  EXPECT_LE(checked.gershgorin_activity, 0.01);
  // The same stage as the geometric fixture but for the coupling: the output disturbance
  // d = (I + P C) e recomputed from either request is the same, the interaction index is lower.
  const v1::PeakFilterRequest geometric = Load("peak_filter_request.json");
  const Stage reference = ReadStage(geometric);
  ASSERT_EQ(reference.K, stage.K);
  double d_error = 0;
  for (int k = 0; k < stage.K; ++k)
    d_error = std::max(d_error, (stage.d[k] - reference.d[k]).norm() / reference.d[k].norm());
  EXPECT_LT(d_error, 1e-6);
  v1::PeakFilterResult geometric_result;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(geometric, &geometric_result).ok());
  const v1::PeakFilterAxis& g = geometric_result.axes(0);
  EXPECT_LT(x.max_interaction_index(), g.max_interaction_index());
  EXPECT_GE(x.alpha(), g.alpha());  // less coupling allows at least as much
  std::cout << "balanced stage: alpha " << x.alpha() << " (ng " << x.alpha_infeasible()
            << "; geometric " << g.alpha() << "), rho " << x.rho() << ", eta " << x.eta()
            << ", activity circle " << checked.circle_activity << " gershgorin "
            << checked.gershgorin_activity << ", max lambda " << x.max_interaction_index()
            << " (geometric " << g.max_interaction_index() << "), d agrees to " << d_error << "\n";
}

// A brute-force search over (rho, eta) (7.22) for the largest alpha that (7.19)-(7.21) allow: the
// CCP's local search must not be beaten by more than the bisection bracket, i.e. the best alpha on
// the grid is below alpha_ng.
TEST(PeakFilter, BruteForceSearchDoesNotBeatTheDesign) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_omit_log(true);
  v1::PeakFilterResult result;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &result).ok());
  ASSERT_TRUE(result.outcome().feasible());
  const v1::PeakFilterAxis& x = result.axes(0);
  const Stage s = ReadStage(request);
  const double g = std::pow(10, 4.0 / 20), phi = 20 * kPi / 180;
  const double sigma = (g * g - 1) / (2 * g * (g * std::cos(phi) - 1));
  const double r_m =
      ((g - 1) * (g - 1) + 2 * g * (1 - std::cos(phi))) / (2 * g * (g * std::cos(phi) - 1));
  Eigen::ArrayXcd L0(s.K);
  Eigen::ArrayXd d(s.K), lambda = Eigen::ArrayXd::Zero(s.K);
  const double fc = x.crossover_hz();
  for (int k = 0; k < s.K; ++k) {
    L0[k] = s.P[k](0, 0) * s.C[k](0, 0);
    d[k] = std::abs(s.d[k](0));
    if (s.f[k] >= fc / 2 && s.f[k] < 2 * fc) lambda[k] = PerronRoot(s.P[k]);
  }
  double best = 0, best_rho = 0, best_eta = 0;
  const int n_rho = 200, n_eta = 120;
  for (int i = 0; i < n_rho; ++i) {
    const double rho = 0.005 + (1.0 - 0.005) * i / (n_rho - 1);
    for (int j = 1; j <= n_eta; ++j) {
      const double eta = rho / 2 * j / n_eta;  // beta eta <= rho
      const Eigen::ArrayXcd F =
          PeakResponse(x.frequency_hz(), rho, eta, request.sample_time_s(), s.f);
      const Eigen::ArrayXcd L = L0 * F;
      if (((L + sigma).abs() < r_m).any()) continue;             // (7.20)
      if ((lambda * L.abs() > (1.0 + L).abs()).any()) continue;  // (7.21)
      const double alpha = ((1.0 + L).abs() / d).minCoeff();     // (7.19)
      if (alpha > best) std::tie(best, best_rho, best_eta) = std::tuple(alpha, rho, eta);
    }
  }
  std::cout << "brute force: alpha " << best << " at rho " << best_rho << ", eta " << best_eta
            << "; design: alpha_ok " << x.alpha() << ", alpha_ng " << x.alpha_infeasible() << "\n";
  EXPECT_GT(best, 0);
  EXPECT_LE(best, x.alpha_infeasible());
  // And the other direction: the design is not more than the bracket (and the brute-force grid's
  // own ~1 %) below the best point found.
  EXPECT_GE(x.alpha(), best / (1.01 * 1.01));
}

// The generalized Gershgorin condition (7.21) really limits the x design: without the band
// ([100, 101] f_c lies above the grid) the largest alpha is more than the bisection tolerance
// higher, and the circle (7.20) is then what limits it (within 1 % of active).
TEST(PeakFilter, TheGershgorinBandLimitsTheXDesign) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_omit_log(true);
  v1::PeakFilterResult with_band, without_band;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &with_band).ok());
  request.add_gershgorin_band(100);
  request.add_gershgorin_band(101);
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &without_band).ok());
  ASSERT_TRUE(with_band.outcome().feasible() && without_band.outcome().feasible());
  const v1::PeakFilterAxis &a = with_band.axes(0), &b = without_band.axes(0);
  EXPECT_EQ(b.max_interaction_index(), 0.0);  // the band is empty
  const double tolerance = 1.01;
  EXPECT_LT(a.alpha(), b.alpha() / tolerance);
  EXPECT_LT(a.alpha_infeasible(), b.alpha());  // the brackets do not even overlap
  const Stage stage = ReadStage(request);
  const Checked checked = CheckAxis(request, stage, b, 4, 20, 2, 100, 101);
  EXPECT_LE(checked.circle_activity, 0.01);
  std::cout << "x axis without the band: alpha " << b.alpha() << " (with " << a.alpha() << "), rho "
            << b.rho() << ", eta " << b.eta() << ", circle activity " << checked.circle_activity
            << "\n";
}

// The x loop alone (a 1 x 1 request): no interaction, so no Gershgorin constraint; the design is
// then limited by the circle alone and reaches a clearly larger alpha than the MIMO design, which
// the Gershgorin bands limit. A given peak_frequency_hz is used as it is.
TEST(PeakFilter, TheXLoopAloneIsLimitedByTheCircle) {
  const v1::PeakFilterRequest full = Load("peak_filter_request.json");
  const Stage s = ReadStage(full);
  v1::PeakFilterRequest request;
  request.set_sample_time_s(full.sample_time_s());
  request.set_omit_log(true);
  request.add_peak_frequency_hz(6.5);
  auto siso = [&](v1::FrequencyResponse* r, auto value) {
    r->set_outputs(1);
    r->set_inputs(1);
    for (int k = 0; k < s.K; ++k) {
      r->add_freq_hz(s.f[k]);
      const Complex v = value(k);
      r->add_re(v.real());
      r->add_im(v.imag());
    }
  };
  siso(request.mutable_plant(), [&](int k) { return s.P[k](0, 0); });
  siso(request.mutable_controller(), [&](int k) { return s.C[k](0, 0); });
  // e_x of the x loop alone: S_xx d_x with d of the 6-DOF data.
  siso(request.mutable_error_spectrum(),
       [&](int k) { return s.d[k](0) / (1.0 + s.P[k](0, 0) * s.C[k](0, 0)); });
  v1::PeakFilterResult result;
  const Status status = peak_filter::DesignPeakFilters(request, &result);
  ASSERT_TRUE(status.ok()) << status.ToString();
  ASSERT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
  const v1::PeakFilterAxis& x = result.axes(0);
  EXPECT_EQ(x.frequency_hz(), 6.5);
  EXPECT_EQ(x.max_interaction_index(), 0.0);
  const Checked checked = CheckAxis(request, ReadStage(request), x);
  EXPECT_LE(checked.circle_activity, 0.01);
  v1::PeakFilterResult mimo;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(full, &mimo).ok());
  EXPECT_GT(x.alpha(), mimo.axes(0).alpha() * 1.01);
  std::cout << "x loop alone: alpha " << x.alpha() << " (MIMO " << mimo.axes(0).alpha() << "), rho "
            << x.rho() << ", eta " << x.eta() << "\n";
}

TEST(PeakFilter, DisturbanceSpectrumGivesTheSameDesignAsTheErrorSpectrum) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_omit_log(true);
  v1::PeakFilterResult from_e;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &from_e).ok());
  // d = (I + P C) e (7.10), computed here.
  const Stage stage = ReadStage(request);
  v1::FrequencyResponse d = request.error_spectrum();
  for (int k = 0; k < stage.K; ++k)
    for (int l = 0; l < stage.n; ++l) {
      d.set_re(k * stage.n + l, stage.d[k](l).real());
      d.set_im(k * stage.n + l, stage.d[k](l).imag());
    }
  request.clear_error_spectrum();
  *request.mutable_disturbance_spectrum() = d;
  v1::PeakFilterResult from_d;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &from_d).ok());
  ASSERT_TRUE(from_d.outcome().feasible());
  EXPECT_NEAR(from_d.axes(0).alpha(), from_e.axes(0).alpha(), 1e-6 * from_e.axes(0).alpha());
  EXPECT_NEAR(from_d.axes(0).rho(), from_e.axes(0).rho(), 1e-5 * from_e.axes(0).rho());
  EXPECT_NEAR(from_d.axes(0).eta(), from_e.axes(0).eta(), 1e-5 * from_e.axes(0).eta());
}

TEST(PeakFilter, NativeAndIpoptAgreeWithinTheBisectionTolerance) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_omit_log(true);
  v1::PeakFilterResult native, ipopt;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &native).ok());
  request.set_backend(v1::CONIC_BACKEND_IPOPT);
  const Status s = peak_filter::DesignPeakFilters(request, &ipopt);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_TRUE(native.outcome().feasible() && ipopt.outcome().feasible())
      << ipopt.outcome().explanation();
  const auto &a = native.axes(0), &b = ipopt.axes(0);
  EXPECT_LE(std::max(a.alpha(), b.alpha()) / std::min(a.alpha(), b.alpha()), 1.01);
  EXPECT_NEAR(a.rho(), b.rho(), 0.01 * a.rho());
  EXPECT_NEAR(a.eta(), b.eta(), 0.01 * a.eta());
  std::cout << "native: alpha " << a.alpha() << " rho " << a.rho() << " eta " << a.eta() << " ("
            << 1e3 * a.time_s() << " ms); ipopt: alpha " << b.alpha() << " rho " << b.rho()
            << " eta " << b.eta() << " (" << 1e3 * b.time_s() << " ms)\n";
}

TEST(PeakFilter, AllSixAxesAtOnce) {
  const v1::PeakFilterRequest request = Load("peak_filter_request_all_axes.json");
  v1::PeakFilterResult result;
  const Status status = peak_filter::DesignPeakFilters(request, &result);
  ASSERT_TRUE(status.ok()) << status.ToString();
  ASSERT_EQ(result.axes_size(), 6) << result.outcome().report();
  EXPECT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
  const Stage stage = ReadStage(request);
  for (const auto& axis : result.axes()) {
    EXPECT_TRUE(axis.feasible()) << axis.name() << ": " << axis.explanation();
    CheckAxis(request, stage, axis);
    // The initial filter held fixed is never beyond the bracket [alpha_ok, alpha_ng].
    EXPECT_GT(axis.alpha_infeasible(), axis.alpha_initial_filter()) << axis.name();
    // alpha_max held: the axis' report line says so.
    const std::string line = ReportLine(result.outcome().report(), axis.name());
    EXPECT_EQ(std::isinf(axis.alpha_infeasible()),
              line.find("alpha at alpha_max") != std::string::npos)
        << line;
    if (std::isinf(axis.alpha_infeasible())) {
      EXPECT_EQ(axis.alpha(), 1e7) << axis.name();
    }
    // The gain margins on either side of -1, recomputed from L = L0 F (item: a filter that makes
    // a -180 deg crossing where |L| > 1 gives a finite lower margin, conditional stability).
    const int l = static_cast<int>(axis.axis());
    Eigen::ArrayXcd L(stage.K);
    const Eigen::ArrayXcd F =
        PeakResponse(axis.frequency_hz(), axis.rho(), axis.eta(), request.sample_time_s(), stage.f);
    for (int k = 0; k < stage.K; ++k) L[k] = stage.P[k](l, l) * stage.C[k](l, l) * F[k];
    const SidedMargins sided = SidedGainMargins(stage.f, L);
    EXPECT_NEAR(axis.after().upper_gain_margin_db(), sided.upper_db, 0.05) << axis.name();
    if (std::isinf(sided.lower_db)) {
      EXPECT_TRUE(std::isinf(axis.after().lower_gain_margin_db())) << axis.name();
    } else {
      EXPECT_NEAR(axis.after().lower_gain_margin_db(), sided.lower_db, 0.05) << axis.name();
    }
    EXPECT_EQ(axis.after().conditionally_stable(), std::isfinite(sided.lower_db)) << axis.name();
    EXPECT_GT(axis.after().upper_gain_margin_db(), 0) << axis.name();
    EXPECT_GT(axis.after().lower_gain_margin_db(), 0) << axis.name();
    EXPECT_EQ(axis.after().conditionally_stable(),
              ReportBlock(result.outcome().report(), axis.name())
                      .find("conditionally stable: a gain "
                            "reduction of") != std::string::npos)
        << axis.name();
    std::cout << axis.name() << ": GM upper " << sided.upper_db << " dB, lower " << sided.lower_db
              << " dB\n";
    EXPECT_LT(axis.sensitivity_at_peak_db_after(), axis.sensitivity_at_peak_db_before());
  }
  // The MIMO loop with all six filters, recomputed.
  const ClosedLoops loops = Close(request, stage, result);
  EXPECT_NEAR(result.loci_distance_after(), loops.loci_after, 1e-9);
  EXPECT_GT(loops.loci_after, 0);
  std::cout << result.outcome().report().substr(0, result.outcome().report().find("  bisection"));

  // An independent MIMO stability check: the filters add no encirclements of the origin by
  // det(I + P C F) over det(I + P C). F is stable and minimum phase and ~1 below and above the
  // grid, so the net change of arg(det(I + P C F) / det(I + P C)) over the grid (1-500 Hz), from
  // the returned filter FRFs, must be 0 (not a multiple of 2 pi).
  std::vector<Eigen::ArrayXcd> filters(stage.n, Eigen::ArrayXcd::Ones(stage.K));
  for (const auto& axis : result.axes()) {
    const v1::FrequencyResponse& frf = axis.filter().frf();
    ASSERT_EQ(frf.freq_hz_size(), stage.K) << axis.name();
    for (int k = 0; k < stage.K; ++k) filters[axis.axis()][k] = Complex(frf.re(k), frf.im(k));
  }
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(stage.n, stage.n);
  double winding_with = 0, winding_without = 0, largest_step = 0;
  Complex previous_with, previous_without;
  for (int k = 0; k < stage.K; ++k) {
    Eigen::VectorXcd fk(stage.n);
    for (int l = 0; l < stage.n; ++l) fk[l] = filters[l][k];
    const Complex with = (I + stage.P[k] * stage.C[k] * fk.asDiagonal()).determinant();
    const Complex without = (I + stage.P[k] * stage.C[k]).determinant();
    if (k > 0) {
      const double step_with = std::arg(with / previous_with);
      const double step_without = std::arg(without / previous_without);
      winding_with += step_with;
      winding_without += step_without;
      largest_step = std::max({largest_step, std::abs(step_with), std::abs(step_without)});
    }
    previous_with = with;
    previous_without = without;
  }
  EXPECT_LT(largest_step, kPi / 2);  // the grid resolves the phase: the unwrapping is unique
  EXPECT_LT(std::abs(winding_with - winding_without) / (2 * kPi), 0.25)
      << "with " << winding_with / (2 * kPi) << " turns, without " << winding_without / (2 * kPi);
  std::cout << "arg det(I + P C F) over the grid: " << winding_with / (2 * kPi)
            << " turns, det(I + "
            << "P C): " << winding_without / (2 * kPi) << " turns (largest step " << largest_step
            << " rad)\n";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int RunCommand(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(PeakFilter, MarginsTheLoopAlreadyViolatesGiveExitCode3AndTheExplanation) {
  const std::string out = testing::TempDir() + "peak_filter_infeasible.json";
  std::filesystem::remove(out);
  EXPECT_EQ(RunCommand(kCli + " design peak_filter --local --plugin-dir " + SERVOTUNE_PLUGIN_DIR +
                       " --request " + kData + "/peak_filter_request_infeasible.json --out " + out +
                       " > /dev/null 2>&1"),
            3);
  v1::PeakFilterResult result;
  ASSERT_TRUE(ParseJson(Slurp(out), &result).ok());
  EXPECT_FALSE(result.outcome().feasible());
  ASSERT_EQ(result.axes_size(), 1);
  EXPECT_FALSE(result.axes(0).feasible());
  EXPECT_NE(result.outcome().explanation().find("circle (7.20) fails already without a filter"),
            std::string::npos)
      << result.outcome().explanation();
  EXPECT_NE(result.outcome().explanation().find("smaller margins"), std::string::npos);
  // The initial checks say where: the circle fails near the crossover.
  bool circle_fails = false;
  for (const auto& c : result.axes(0).initial_checks())
    if (c.constraint() == "circle (7.20)" && c.worst_margin() < 0 && !c.relax().empty())
      circle_fails = true;
  EXPECT_TRUE(circle_fails);
}

// An initial filter that violates the circle and the Gershgorin bands (a 39 dB peak): the checks
// say so and where, and the CCP's phase one still reaches the design.
TEST(PeakFilter, AnInfeasibleInitialFilterIsReportedAndRecoveredFrom) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_omit_log(true);
  v1::PeakFilterResult reference;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &reference).ok());
  request.set_rho_init(0.9);
  request.set_eta_init(0.01);
  v1::PeakFilterResult result;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &result).ok());
  ASSERT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
  const v1::PeakFilterAxis& x = result.axes(0);
  int failing = 0;
  for (const auto& c : x.initial_checks()) {
    if (c.worst_margin() < 0) {
      ++failing;
      EXPECT_FALSE(c.relax().empty()) << c.constraint();
      EXPECT_GT(c.frequency_hz(), 10.0);  // near the crossover, not at the peak
    }
  }
  EXPECT_EQ(failing, 2);  // circle and Gershgorin
  EXPECT_EQ(x.alpha_initial_filter(), 0.0);
  EXPECT_LE(std::max(x.alpha(), reference.axes(0).alpha()) /
                std::min(x.alpha(), reference.axes(0).alpha()),
            1.01);
  EXPECT_NE(result.outcome().report().find("the initial filter was infeasible"), std::string::npos);
  CheckAxis(request, ReadStage(request), x);
}

TEST(PeakFilter, AnAllowedOffDiagonalControllerIsReducedToItsDiagonal) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_omit_log(true);
  v1::PeakFilterResult diagonal;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &diagonal).ok());
  for (int k = 0; k < request.controller().freq_hz_size(); ++k)
    request.mutable_controller()->set_re(k * 36 + 1, 1e3);  // C_xy
  request.set_allow_offdiagonal_controller(true);
  v1::PeakFilterResult result;
  ASSERT_TRUE(peak_filter::DesignPeakFilters(request, &result).ok());
  EXPECT_EQ(result.axes(0).rho(), diagonal.axes(0).rho());
  EXPECT_EQ(result.axes(0).alpha(), diagonal.axes(0).alpha());
  EXPECT_EQ(result.rms_error_after(0), diagonal.rms_error_after(0));
}

struct BadInput {
  const char* what;
  void (*mutate)(v1::PeakFilterRequest*);
  const char* field;
};

TEST(PeakFilter, BadInputIsRejectedNamingTheField) {
  const v1::PeakFilterRequest good = Load("peak_filter_request.json");
  const BadInput cases[] = {
      {"no plant", [](v1::PeakFilterRequest* r) { r->clear_plant(); }, "plant"},
      {"NaN in the plant", [](v1::PeakFilterRequest* r) { r->mutable_plant()->set_re(7, NAN); },
       "plant.re"},
      {"non-diagonal controller",
       [](v1::PeakFilterRequest* r) { r->mutable_controller()->set_re(1, 0.5); },
       "controller.re[k=0][out=0][in=1]"},
      {"both spectra",
       [](v1::PeakFilterRequest* r) { *r->mutable_disturbance_spectrum() = r->error_spectrum(); },
       "error_spectrum"},
      {"no spectrum", [](v1::PeakFilterRequest* r) { r->clear_error_spectrum(); },
       "error_spectrum"},
      {"axis out of range", [](v1::PeakFilterRequest* r) { r->add_axes(6); }, "axes[1]"},
      {"axis twice", [](v1::PeakFilterRequest* r) { r->add_axes(0); }, "axes[1]"},
      {"peak frequency outside the grid",
       [](v1::PeakFilterRequest* r) {
         for (int i = 0; i < 6; ++i) r->add_peak_frequency_hz(i == 2 ? 900.0 : 0.0);
       },
       "peak_frequency_hz[2]"},
      {"beta <= 1", [](v1::PeakFilterRequest* r) { r->set_beta(0.5); }, "beta"},
      {"eta_init above rho_init / beta", [](v1::PeakFilterRequest* r) { r->set_eta_init(0.008); },
       "eta_init"},
      {"unknown backend",
       [](v1::PeakFilterRequest* r) { r->set_backend(static_cast<v1::ConicBackend>(7)); },
       "backend"},
      {"one-sided band", [](v1::PeakFilterRequest* r) { r->add_gershgorin_band(0.5); },
       "gershgorin_band"},
      {"phase margin 95", [](v1::PeakFilterRequest* r) { r->set_phase_margin_deg(95); },
       "phase_margin_deg"},
      {"imaginary off-diagonal controller",
       [](v1::PeakFilterRequest* r) { r->mutable_controller()->set_im(36 * 3 + 1, 0.5); },
       "controller.im[k=3][out=0][in=1]"},
      {"alpha_max below alpha_min", [](v1::PeakFilterRequest* r) { r->set_alpha_max(10); },
       "alpha_max"},
      {"sample time too long", [](v1::PeakFilterRequest* r) { r->set_sample_time_s(0.01); },
       "sample_time_s"},
  };
  for (const auto& bad : cases) {
    v1::PeakFilterRequest request = good;
    bad.mutate(&request);
    v1::PeakFilterResult result;
    const Status s = peak_filter::DesignPeakFilters(request, &result);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad.what << ": " << s.ToString();
    EXPECT_EQ(s.field().rfind(bad.field, 0), 0u) << bad.what << ": " << s.ToString();
  }
}

// 0.5 dB with 60 deg: g_m cos(Phi_m) < 1, no circle. The error names phase_margin_deg (not a
// composite path) and gives the advice that works: raise g_m above -20 log10 cos(Phi_m) = 6.02
// dB or lower Phi_m below acos(1 / g_m) = 19.25 deg (computed here), each of which gives a circle,
// while lowering g_m does not.
TEST(PeakFilter, MarginsWithoutACircleGiveAdviceThatWorks) {
  v1::PeakFilterRequest request = Load("peak_filter_request.json");
  request.set_gain_margin_db(0.5);
  request.set_phase_margin_deg(60);
  v1::PeakFilterResult result;
  const Status s = peak_filter::DesignPeakFilters(request, &result);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.field(), "phase_margin_deg") << s.ToString();
  const double needed_db = -20 * std::log10(std::cos(60 * kPi / 180));
  const double allowed_deg = std::acos(std::pow(10, -0.5 / 20)) * 180 / kPi;
  EXPECT_NEAR(needed_db, 6.0206, 1e-4);
  EXPECT_NE(s.message().find("raise gain_margin_db above 6.02"), std::string::npos) << s.ToString();
  EXPECT_NE(s.message().find("lower phase_margin_deg below 19.25"), std::string::npos)
      << s.ToString() << " (acos(1 / g_m) = " << allowed_deg << " deg)";
  EXPECT_EQ(s.message().find("lower one of them"), std::string::npos);
  EXPECT_TRUE(mimo::MarginCircleFrom(needed_db * 1.001, 60).ok());
  EXPECT_TRUE(mimo::MarginCircleFrom(0.5, allowed_deg * 0.999).ok());
  EXPECT_FALSE(mimo::MarginCircleFrom(0.25, 60).ok());  // lowering g_m makes it worse
}

}  // namespace
}  // namespace servotune
