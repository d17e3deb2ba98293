// The resonant-filter design (resonant_filter.h). Notation as in Mae's thesis ch. 6 and DESIGN.md
// §3.2; per plant case c and grid point k (both implicit in the array expressions):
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
//                          min|1+G_c|)) Re(conj(1 + G) w) >= 0               (6.4d)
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
#include "resonant_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <string>

#include "servotune/sdk/ccp/ccp.h"
#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/lti/filters.h"

namespace servotune::resonant_filter {
namespace {

using Complex = std::complex<double>;
using Eigen::ArrayXcd;
using Eigen::ArrayXd;
using Eigen::ArrayXXcd;
using Eigen::ArrayXXd;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

constexpr int kDefaultFilters = 8;
constexpr double kDefaultSpacingHz = 100.0;
constexpr double kDefaultZeta = 0.05;
constexpr double kDefaultMarginDb = 6.0;
constexpr double kDefaultTolerance = 1e-3;
constexpr int kDefaultIterations = 50;
constexpr double kDefaultTrustRegion = 0.5;
// The true violation (relative to |1 + L|) an accepted iterate may have: the interior-point
// solutions meet their constraints to about this.
constexpr double kFeasibilityTolerance = 1e-8;
// A point seeds the working set when its constraint is this close to active (tightness 1) at the
// iterate; 0.8 gave the fewest screening rounds per CCP iteration on the HDD benchmark.
constexpr double kSeedTightness = 0.8;

std::string Fmt(const char* format, double a) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, a);
  return buffer;
}

std::string Indexed(const std::string& field, int i) {
  std::string s = field;
  s += '[';
  s += std::to_string(i);
  s += ']';
  return s;
}

// ------------------------------------------------------------------------------------------------
// Input

// The request's data on one grid: K frequencies x C cases.
struct LoopData {
  ArrayXd freq_hz;
  ArrayXXcd gp, gv, d;  // K x C
  std::vector<std::string> names;
  int points() const { return static_cast<int>(freq_hz.size()); }
  int cases() const { return static_cast<int>(gp.cols()); }
};

// The settled options (defaults applied).
struct Settings {
  double sample_time_s = 0;
  std::vector<double> frequencies_hz;
  bool identified = false;
  int n_filters = kDefaultFilters;
  double min_spacing_hz = kDefaultSpacingHz;
  double zeta_r = kDefaultZeta;
  bool pzt = true, vcm = true;
  double margin = 0.5;  // 1/|w_s|, linear
  bool stroke_limit = true, phase_condition = true;
  double tolerance = kDefaultTolerance;
  int max_iterations = kDefaultIterations;
  double trust_region = kDefaultTrustRegion;
  conic::Backend backend = conic::Backend::kNative;
  bool full_grid = false;
  bool omit_spectra = false;
  double spectrum_bin_hz = 0;  // B of d's DFT; 0 = one grid point per bin
};

// One 1 x 1 FRF of a case into column `column` of `out`; its grid must be empty or the request's.
Status ReadSiso(const v1::FrequencyResponse& proto, const ArrayXd& grid, const std::string& field,
                ArrayXXcd* out, int column, double* sample_time_s) {
  const int K = static_cast<int>(grid.size());
  if (proto.outputs() != 1 || proto.inputs() != 1) {
    return InvalidArgument(field, "is " + std::to_string(proto.outputs()) + " x " +
                                      std::to_string(proto.inputs()) + ", expected 1 x 1");
  }
  if (proto.freq_hz_size() != 0) {
    if (proto.freq_hz_size() != K) {
      return InvalidArgument(field + ".freq_hz", "has " + std::to_string(proto.freq_hz_size()) +
                                                     " points, the request's grid " +
                                                     std::to_string(K));
    }
    for (int k = 0; k < K; ++k) {
      if (!(std::abs(proto.freq_hz(k) - grid[k]) <= 1e-9 * std::abs(grid[k]))) {
        return InvalidArgument(Indexed(field + ".freq_hz", k), Fmt("%.17g", proto.freq_hz(k)) +
                                                                   " differs from the request's " +
                                                                   Fmt("%.17g", grid[k]));
      }
    }
  }
  if (proto.re_size() != K || proto.im_size() != K) {
    return InvalidArgument(
        field + (proto.re_size() != K ? ".re" : ".im"),
        "has " + std::to_string(proto.re_size() != K ? proto.re_size() : proto.im_size()) +
            " values, expected " + std::to_string(K));
  }
  const Eigen::Map<const ArrayXd> re(proto.re().data(), K), im(proto.im().data(), K);
  for (int k = 0; k < K; ++k) {
    if (!std::isfinite(re[k])) {
      return InvalidArgument(Indexed(field + ".re", k), Fmt("%g", re[k]) + " is not finite");
    }
    if (!std::isfinite(im[k])) {
      return InvalidArgument(Indexed(field + ".im", k), Fmt("%g", im[k]) + " is not finite");
    }
  }
  out->col(column).real() = re;
  out->col(column).imag() = im;
  const double ts = proto.sample_time_s();
  if (!(std::isfinite(ts) && ts >= 0)) {
    return InvalidArgument(field + ".sample_time_s", Fmt("%g", ts) + " is not a sample time");
  }
  if (ts > 0) {
    if (*sample_time_s > 0 && std::abs(ts - *sample_time_s) > 1e-9 * ts) {
      return InvalidArgument(field + ".sample_time_s",
                             Fmt("%.10g", ts) + " differs from " + Fmt("%.10g", *sample_time_s));
    }
    *sample_time_s = ts;
  }
  return {};
}

Status ReadRequest(const v1::ResonantFilterRequest& request, LoopData* data, Settings* settings) {
  const int K = request.freq_hz_size();
  if (K < 3) return InvalidArgument("freq_hz", "has " + std::to_string(K) + " points, at least 3");
  data->freq_hz = Eigen::Map<const ArrayXd>(request.freq_hz().data(), K);
  for (int k = 0; k < K; ++k) {
    const double f = data->freq_hz[k];
    if (!(std::isfinite(f) && f > 0)) {
      return InvalidArgument(Indexed("freq_hz", k), Fmt("%g", f) + " is not a positive frequency");
    }
    if (k > 0 && !(f > data->freq_hz[k - 1])) {
      return InvalidArgument(Indexed("freq_hz", k), Fmt("%.17g", f) +
                                                        " is not greater than the previous " +
                                                        Fmt("%.17g", data->freq_hz[k - 1]));
    }
  }
  const int C = request.cases_size();
  if (C < 1) return InvalidArgument("cases", "no plant case given");
  // The screened grid indexes 4 constraint families x cases x frequencies with an int.
  if (4.0 * C * K > static_cast<double>(std::numeric_limits<int>::max())) {
    return InvalidArgument("cases", std::to_string(C) + " cases x " + std::to_string(K) +
                                        " points are too many grid points");
  }
  data->gp.resize(K, C);
  data->gv.resize(K, C);
  data->d.resize(K, C);
  double frf_sample_time = 0;
  for (int c = 0; c < C; ++c) {
    const v1::ResonantFilterCase& rc = request.cases(c);
    const std::string field = Indexed("cases", c);
    if (Status s =
            ReadSiso(rc.g_pzt(), data->freq_hz, field + ".g_pzt", &data->gp, c, &frf_sample_time);
        !s.ok())
      return s;
    if (Status s =
            ReadSiso(rc.g_vcm(), data->freq_hz, field + ".g_vcm", &data->gv, c, &frf_sample_time);
        !s.ok())
      return s;
    if (Status s = ReadSiso(rc.disturbance(), data->freq_hz, field + ".disturbance", &data->d, c,
                            &frf_sample_time);
        !s.ok())
      return s;
    data->names.push_back(rc.name().empty() ? "case " + std::to_string(c + 1) : rc.name());
  }
  if (!(data->d.abs().maxCoeff() > 0)) {
    return InvalidArgument("cases", "every disturbance spectrum is zero: nothing to reject");
  }
  // Every case's loop must keep a distance from -1 (else S is undefined there).
  for (int c = 0; c < C; ++c) {
    Index k;
    const double m = (1.0 + data->gp.col(c) + data->gv.col(c)).abs().minCoeff(&k);
    if (!(m > 1e-12)) {
      return InvalidArgument(Indexed("cases", c),
                             "1 + G_p + G_v vanishes at " + Fmt("%g Hz", data->freq_hz[k]));
    }
  }

  Settings& s = *settings;
  s.sample_time_s = request.sample_time_s();
  if (!(std::isfinite(s.sample_time_s) && s.sample_time_s >= 0)) {
    return InvalidArgument("sample_time_s", Fmt("%g", s.sample_time_s) + " is not a sample time");
  }
  if (s.sample_time_s == 0) s.sample_time_s = frf_sample_time;
  if (s.sample_time_s == 0) {
    return InvalidArgument("sample_time_s",
                           "0 and the FRFs carry none: the filters need the controller's sample "
                           "time (the FRFs are those of the discrete loop)");
  }
  const double nyquist = 0.5 / s.sample_time_s;
  if (data->freq_hz[K - 1] > nyquist * (1 + 1e-9)) {
    return InvalidArgument(Indexed("freq_hz", K - 1), Fmt("%.10g Hz", data->freq_hz[K - 1]) +
                                                          " is above the Nyquist " +
                                                          Fmt("frequency %.10g Hz", nyquist));
  }
  if (request.n_filters() < 0) {
    return InvalidArgument("n_filters", std::to_string(request.n_filters()) + " is negative");
  }
  s.n_filters = request.n_filters() == 0 ? kDefaultFilters : request.n_filters();
  if (!(std::isfinite(request.min_spacing_hz()) && request.min_spacing_hz() >= 0)) {
    return InvalidArgument(
        "min_spacing_hz", Fmt("%g", request.min_spacing_hz()) + " is not a non-negative frequency");
  }
  s.min_spacing_hz = request.min_spacing_hz() == 0 ? kDefaultSpacingHz : request.min_spacing_hz();
  for (int i = 0; i < request.frequencies_hz_size(); ++i) {
    const double f = request.frequencies_hz(i);
    if (!(std::isfinite(f) && f > 0 && f < nyquist)) {
      return InvalidArgument(Indexed("frequencies_hz", i),
                             Fmt("%g Hz", f) + " is not in (0, Nyquist " + Fmt("%g Hz)", nyquist));
    }
    for (int j = 0; j < i; ++j) {
      if (request.frequencies_hz(j) == f) {
        return InvalidArgument(
            Indexed("frequencies_hz", i),
            Fmt("%g Hz", f) + " is given twice (also at " + Indexed("frequencies_hz", j) + ")");
      }
    }
    s.frequencies_hz.push_back(f);
  }
  if (!(std::isfinite(request.zeta_r()) && request.zeta_r() >= 0)) {
    return InvalidArgument("zeta_r", Fmt("%g", request.zeta_r()) + " is not a positive damping");
  }
  s.zeta_r = request.zeta_r() == 0 ? kDefaultZeta : request.zeta_r();
  switch (request.actuators()) {
    case v1::RESONANT_ACTUATORS_BOTH:
      break;
    case v1::RESONANT_ACTUATORS_PZT:
      s.vcm = false;
      break;
    case v1::RESONANT_ACTUATORS_VCM:
      s.pzt = false;
      break;
    default:
      return InvalidArgument("actuators",
                             std::to_string(request.actuators()) + " is not one of BOTH, PZT, VCM");
  }
  if (!(std::isfinite(request.modulus_margin_db()) && request.modulus_margin_db() >= 0)) {
    return InvalidArgument("modulus_margin_db", Fmt("%g", request.modulus_margin_db()) +
                                                    " is not a non-negative margin in dB");
  }
  const double margin_db =
      request.modulus_margin_db() == 0 ? kDefaultMarginDb : request.modulus_margin_db();
  s.margin = std::pow(10.0, -margin_db / 20.0);
  s.stroke_limit = !request.has_stroke_limit() || request.stroke_limit();
  s.phase_condition = !request.has_phase_condition() || request.phase_condition();
  if (!(std::isfinite(request.tolerance()) && request.tolerance() >= 0 &&
        request.tolerance() < 1)) {
    return InvalidArgument("tolerance", Fmt("%g", request.tolerance()) + " is not in [0, 1)");
  }
  s.tolerance = request.tolerance() == 0 ? kDefaultTolerance : request.tolerance();
  if (request.max_iterations() < 0) {
    return InvalidArgument("max_iterations",
                           std::to_string(request.max_iterations()) + " is negative");
  }
  s.max_iterations = request.max_iterations() == 0 ? kDefaultIterations : request.max_iterations();
  if (!(std::isfinite(request.trust_region()) && request.trust_region() >= 0)) {
    return InvalidArgument("trust_region",
                           Fmt("%g", request.trust_region()) + " is not a non-negative radius");
  }
  s.trust_region = request.trust_region() == 0 ? kDefaultTrustRegion : request.trust_region();
  switch (request.backend()) {
    case v1::RESONANT_BACKEND_NATIVE:
      s.backend = conic::Backend::kNative;
      break;
    case v1::RESONANT_BACKEND_IPOPT:
      s.backend = conic::Backend::kIpopt;
      break;
    default:
      return InvalidArgument("backend",
                             std::to_string(request.backend()) + " is not NATIVE or IPOPT");
  }
  s.full_grid = request.full_grid();
  s.omit_spectra = request.omit_spectra();
  if (!(std::isfinite(request.spectrum_bin_hz()) && request.spectrum_bin_hz() >= 0)) {
    return InvalidArgument("spectrum_bin_hz", Fmt("%g", request.spectrum_bin_hz()) +
                                                  " is not a non-negative bin width in Hz");
  }
  s.spectrum_bin_hz = request.spectrum_bin_hz();
  return {};
}

// ------------------------------------------------------------------------------------------------
// The design problem

enum class Family { kObjective, kStroke, kModulus, kPhase };

// Responses of the loops at a point x of the parameters.
struct Loops {
  ArrayXXcd w;   // 1 + L, K x C
  ArrayXXcd lp;  // L_p = G_p F_p
};

class ResonantDesign : public ccp::Convexification {
 public:
  ResonantDesign(const LoopData& data, const Settings& settings,
                 const std::vector<lti::ResonantFilter::Basis>& bases, double stroke_limit,
                 const ArrayXd& modulus_bound, double error_scale, const plugin::Context& context)
      : data_(data),
        settings_(settings),
        K_(data.points()),
        C_(data.cases()),
        n_filters_(static_cast<int>(bases.size())),
        modulus_bound_(modulus_bound),
        context_(context) {
    basis_.resize(K_, 2 * n_filters_);
    for (int i = 0; i < n_filters_; ++i) {
      basis_.col(2 * i) = bases[i].rho1.matrix();
      basis_.col(2 * i + 1) = bases[i].rho2.matrix();
    }
    w_given_ = 1.0 + data.gp + data.gv;
    abs_w_given_ = w_given_.abs();
    d_scaled_ = data.d.abs() / error_scale;
    d_stroke_ = data.d.abs() / stroke_limit;
    families_.push_back(Family::kObjective);
    if (settings.stroke_limit) families_.push_back(Family::kStroke);
    families_.push_back(Family::kModulus);
    if (settings.phase_condition) families_.push_back(Family::kPhase);
    if (settings.pzt) actuators_.push_back(0);
    if (settings.vcm) actuators_.push_back(1);
  }

  int num_rho() const { return 2 * n_filters_ * static_cast<int>(actuators_.size()); }
  int num_variables() const override { return num_rho() + 1; }
  int gamma_index() const { return num_rho(); }

  // rho of actuator a (0 = pzt, 1 = vcm) within x, or zeros when it is not designed.
  VectorXd Rho(const VectorXd& x, int actuator) const {
    for (size_t j = 0; j < actuators_.size(); ++j) {
      if (actuators_[j] == actuator) {
        return x.segment(2 * n_filters_ * static_cast<Index>(j), 2 * n_filters_);
      }
    }
    return VectorXd::Zero(2 * n_filters_);
  }

  // F_a - 1 on the grid.
  ArrayXcd FilterMinusOne(const VectorXd& x, int actuator) const {
    return (basis_ * Rho(x, actuator).cast<Complex>()).array();
  }

  Loops Evaluate(const VectorXd& x) const {
    const ArrayXcd fp1 = FilterMinusOne(x, 0), fv1 = FilterMinusOne(x, 1);
    Loops loops;
    loops.w = w_given_ + data_.gp.colwise() * fp1 + data_.gv.colwise() * fv1;
    loops.lp = data_.gp.colwise() * (1.0 + fp1);
    return loops;
  }

  // f(x) = -gamma_true = -1 / max |e| (scaled): minimised.
  double Objective(const VectorXd& x) override {
    const Loops& loops = Cached(x);
    return -1.0 / (d_scaled_ / loops.w.abs()).maxCoeff();
  }

  // The largest violation of (6.14c-d) and (6.4d), relative to |1 + L|.
  double Violation(const VectorXd& x) override {
    const Loops& loops = Cached(x);
    const ArrayXXd abs_w = loops.w.abs();
    double v = (((-abs_w).rowwise() + modulus_bound_.transpose()) / abs_w).maxCoeff();
    if (settings_.stroke_limit)
      v = std::max(v, ((loops.lp.abs() * d_stroke_ - abs_w) / abs_w).maxCoeff());
    if (settings_.phase_condition) {
      v = std::max(v,
                   (-(w_given_.conjugate() * loops.w).real() / (abs_w_given_ * abs_w)).maxCoeff());
    }
    return std::max(0.0, v);
  }

  int grid_size() const override { return static_cast<int>(families_.size()) * C_ * K_; }

  Status Convexify(const VectorXd& x_k, conic::Problem* subproblem) override {
    std::vector<int> all(grid_size());
    std::iota(all.begin(), all.end(), 0);
    return ConvexifyOnPoints(x_k, all, subproblem);
  }

  Status ConvexifyOnPoints(const VectorXd& x_k, std::span<const int> points,
                           conic::Problem* subproblem) override {
    if (context_.cancelled()) return plugin::Context::Cancelled();
    Linearise(x_k);
    const int n = num_variables(), nr = num_rho();
    VectorXd c = VectorXd::Zero(n);
    c[gamma_index()] = -1.0;  // (6.15a) minimise -gamma
    subproblem->SetObjective(c);

    int rows = 0, cones = 0;
    for (int g : points) (FamilyOf(g) == Family::kStroke ? cones : rows) += 1;
    MatrixXd G = MatrixXd::Zero(rows, n);
    VectorXd h(rows);
    VectorXcd a(cones);
    MatrixXcd A = MatrixXcd::Zero(cones, n);
    VectorXd b(cones);
    MatrixXd g_rows = MatrixXd::Zero(cones, n);
    Eigen::RowVectorXcd coefficient(nr);  // d w / d rho at the point
    int row = 0, cone = 0;
    for (int g : points) {
      const Family family = FamilyOf(g);
      const int c_index = (g / K_) % C_, k = g % K_;
      Coefficients(k, c_index, &coefficient);
      const Complex u = lin_u_(k, c_index);
      const double inv_abs = 1.0 / lin_abs_w_(k, c_index);
      const double projected_given = (u * w_given_(k, c_index)).real() * inv_abs;
      switch (family) {
        case Family::kObjective:  // (6.15b): gamma |d| - Re(u w(x)) <= 0, over |w_k|
          G.row(row).head(nr) = -(u * coefficient).real() * inv_abs;
          G(row, gamma_index()) = d_scaled_(k, c_index) * inv_abs;
          h[row++] = projected_given;
          break;
        case Family::kModulus:  // (6.15d): r_c - Re(u w(x)) <= 0, over |w_k|
          G.row(row).head(nr) = -(u * coefficient).real() * inv_abs;
          h[row++] = projected_given - modulus_bound_[c_index] * inv_abs;
          break;
        case Family::kPhase: {  // (6.4d) exact: -Re(conj(1 + G) w(x)) <= 0, over |1 + G|^2
          const Complex v = std::conj(w_given_(k, c_index)) / std::norm(w_given_(k, c_index));
          G.row(row).head(nr) = -(v * coefficient).real();
          h[row++] = 1.0;
          break;
        }
        case Family::kStroke: {  // (6.14c), cone exact: |d| |L_p(x)| / y_p,max <= Re(u w(x))
          const double scale = d_stroke_(k, c_index) * inv_abs;
          a[cone] = data_.gp(k, c_index) * scale;
          if (settings_.pzt) {
            A.row(cone).head(2 * n_filters_) =
                data_.gp(k, c_index) * basis_.row(k) * scale;  // the pzt rho come first
          }
          b[cone] = projected_given;
          g_rows.row(cone).head(nr) = (u * coefficient).real() * inv_abs;
          ++cone;
          break;
        }
      }
    }
    if (rows > 0) subproblem->AddLinear("linearised |1 + L| and phase", std::move(G), std::move(h));
    if (cones > 0) {
      subproblem->AddCones("stroke", std::move(a), std::move(A), std::move(b), std::move(g_rows));
    }
    return Status::Ok();
  }

  void SubproblemViolation(const VectorXd& x_k, const VectorXd& x,
                           Eigen::Ref<VectorXd> violation) override {
    Linearise(x_k);
    const Loops& loops = Cached(x);
    const ArrayXXd projected = (lin_u_ * loops.w).real() / lin_abs_w_;
    const Index block = static_cast<Index>(C_) * K_;
    for (size_t f = 0; f < families_.size(); ++f) {
      Eigen::Map<ArrayXXd> out(violation.data() + f * block, K_, C_);
      switch (families_[f]) {
        case Family::kObjective:
          out = x[gamma_index()] * d_scaled_ / lin_abs_w_ - projected;
          break;
        case Family::kModulus:
          out = (1.0 / lin_abs_w_).rowwise() * modulus_bound_.transpose() - projected;
          break;
        case Family::kPhase:
          out = -(w_given_.conjugate() * loops.w).real() / abs_w_given_.square();
          break;
        case Family::kStroke:
          out = loops.lp.abs() * d_stroke_ / lin_abs_w_ - projected;
          break;
      }
      out = out.max(0.0);
    }
  }

  // The points whose constraint is nearly active at x_k: per family and case the local maxima of
  // its tightness (1 = active) above kSeedTightness, and the tightest point. Most of them are the
  // active set of the next subproblem, so screening needs fewer rounds.
  std::vector<int> SeedPoints(const VectorXd& x_k) override {
    Linearise(x_k);
    const Loops& loops = Cached(x_k);
    const double gamma = x_k[gamma_index()];
    std::vector<int> seeds;
    ArrayXd tightness(K_);
    for (size_t f = 0; f < families_.size(); ++f) {
      for (int c = 0; c < C_; ++c) {
        switch (families_[f]) {
          case Family::kObjective:  // gamma |d| / |w|
            tightness = gamma * d_scaled_.col(c) / lin_abs_w_.col(c);
            break;
          case Family::kModulus:  // r_c / |w|
            tightness = modulus_bound_[c] / lin_abs_w_.col(c);
            break;
          case Family::kPhase:  // 1 - cos(angle((1 + L) / (1 + G)))
            tightness = 1.0 - (w_given_.col(c).conjugate() * loops.w.col(c)).real() /
                                  (abs_w_given_.col(c) * lin_abs_w_.col(c));
            break;
          case Family::kStroke:  // |y_p| / y_p,max
            tightness = loops.lp.col(c).abs() * d_stroke_.col(c) / lin_abs_w_.col(c);
            break;
        }
        Index tightest;
        tightness.maxCoeff(&tightest);
        seeds.push_back(PointIndex(static_cast<int>(f), c, static_cast<int>(tightest)));
        for (int k = 1; k + 1 < K_; ++k) {
          if (tightness[k] >= kSeedTightness && tightness[k] >= tightness[k - 1] &&
              tightness[k] >= tightness[k + 1] && k != tightest) {
            seeds.push_back(PointIndex(static_cast<int>(f), c, k));
          }
        }
      }
    }
    return seeds;
  }

 private:
  Family FamilyOf(int g) const { return families_[g / (C_ * K_)]; }
  int PointIndex(int family, int c, int k) const { return (family * C_ + c) * K_ + k; }

  // d w / d rho at (k, c): G_p b(k) for the pzt parameters, G_v b(k) for the vcm ones.
  void Coefficients(int k, int c, Eigen::RowVectorXcd* coefficient) const {
    for (size_t j = 0; j < actuators_.size(); ++j) {
      const Complex g = actuators_[j] == 0 ? data_.gp(k, c) : data_.gv(k, c);
      coefficient->segment(2 * n_filters_ * static_cast<Index>(j), 2 * n_filters_) =
          g * basis_.row(k);
    }
  }

  const Loops& Cached(const VectorXd& x) {
    if (cached_x_.size() != x.size() || cached_x_ != x) {
      cached_ = Evaluate(x);
      cached_x_ = x;
    }
    return cached_;
  }

  // u_k = conj(w(x_k)) / |w(x_k)| and |w(x_k)|, once per iterate.
  void Linearise(const VectorXd& x_k) {
    if (lin_x_.size() == x_k.size() && lin_x_ == x_k) return;
    const Loops& loops = Cached(x_k);
    lin_abs_w_ = loops.w.abs();
    lin_u_ = loops.w.conjugate() / lin_abs_w_;
    lin_x_ = x_k;
    ++linearisations_;
    const double worst = (d_scaled_ / lin_abs_w_).maxCoeff();
    context_.Report(std::min(0.99, static_cast<double>(linearisations_) / settings_.max_iterations),
                    linearisations_, worst, "CCP iteration " + std::to_string(linearisations_));
  }

  const LoopData& data_;
  const Settings& settings_;
  const int K_, C_, n_filters_;
  MatrixXcd basis_;  // K x 2 n_filters: b1_i, b2_i as implemented at T_s
  ArrayXXcd w_given_;
  ArrayXXd abs_w_given_, d_scaled_, d_stroke_;
  ArrayXd modulus_bound_;  // r_c per case
  std::vector<Family> families_;
  std::vector<int> actuators_;  // 0 = pzt, 1 = vcm, in variable order
  const plugin::Context& context_;

  VectorXd cached_x_;
  Loops cached_;
  VectorXd lin_x_;
  ArrayXXcd lin_u_;
  ArrayXXd lin_abs_w_;
  int linearisations_ = 0;
};

// The weights q_k of RMS^2 = sum_k q_k |x_k|^2 for a one-sided amplitude spectrum x (|x_k| = the
// amplitude A of the sinusoid in bin k, as the HDD benchmark's d = (2/N) DFT): q_k = n_k / 2 below
// Nyquist (a sinusoid's RMS is A / sqrt(2)), and q_K = 2 n_K at a point at Nyquist 1/(2 T_s)
// (that bin is scaled (1/N) DFT, so |x_K| = A with RMS A, and only half of it lies in the band:
// n_K = 1/2 on a grid of one point per bin gives |x_K|^2). n_k is the number of DFT bins of width
// B the point stands for: with B = 0 every point is one bin (n_k = 1, 1/2 at Nyquist); else its
// cell (meeting the neighbours' midway, the outer cells reaching B/2 beyond the first and last
// point, clipped at Nyquist) over B, the rectangle rule, which gives the same n_k on a grid with
// spacing B. The grid is above 0 Hz (ReadRequest), so there is no DC bin.
ArrayXd RmsWeights(const ArrayXd& freq_hz, double bin_hz, double nyquist_hz) {
  const Index K = freq_hz.size();
  ArrayXd bins = ArrayXd::Ones(K);
  const bool last_at_nyquist = std::abs(freq_hz[K - 1] - nyquist_hz) <= 1e-9 * nyquist_hz;
  if (bin_hz > 0) {
    ArrayXd lower(K), upper(K);
    lower[0] = std::max(0.0, freq_hz[0] - bin_hz / 2);
    lower.tail(K - 1) = (freq_hz.head(K - 1) + freq_hz.tail(K - 1)) / 2;
    upper.head(K - 1) = lower.tail(K - 1);
    upper[K - 1] = std::min(nyquist_hz, freq_hz[K - 1] + bin_hz / 2);
    bins = (upper - lower) / bin_hz;
  } else if (last_at_nyquist) {
    bins[K - 1] = 0.5;
  }
  ArrayXd weights = bins / 2;
  if (last_at_nyquist) weights[K - 1] = 2 * bins[K - 1];
  return weights;
}

double Rms(const ArrayXd& weights, const ArrayXd& amplitude) {
  return std::sqrt((weights * amplitude.square()).sum());
}

}  // namespace

std::vector<double> LargestPeaksHz(const ArrayXd& freq_hz, const ArrayXd& magnitude, int count,
                                   double min_spacing_hz) {
  std::vector<Index> maxima;
  for (Index k = 1; k + 1 < freq_hz.size(); ++k) {
    if (magnitude[k] > magnitude[k - 1] && magnitude[k] >= magnitude[k + 1]) maxima.push_back(k);
  }
  std::stable_sort(maxima.begin(), maxima.end(),
                   [&](Index a, Index b) { return magnitude[a] > magnitude[b]; });
  std::vector<double> picked;
  for (Index k : maxima) {
    if (static_cast<int>(picked.size()) >= count) break;
    const bool apart = std::all_of(picked.begin(), picked.end(), [&](double f) {
      return std::abs(freq_hz[k] - f) >= min_spacing_hz;
    });
    if (apart) picked.push_back(freq_hz[k]);
  }
  return picked;
}

Status Design(const v1::ResonantFilterRequest& request, v1::ResonantFilterResult* result,
              const plugin::Context& context) {
  const auto start = std::chrono::steady_clock::now();
  LoopData data;
  Settings settings;
  if (Status s = ReadRequest(request, &data, &settings); !s.ok()) return s;
  const int K = data.points(), C = data.cases();

  // The given loops: S d (6.11), the stroke (6.12) and y_p,max (6.13), the margins.
  const ArrayXXcd w_given = 1.0 + data.gp + data.gv;
  const ArrayXXd error_before = data.d.abs() / w_given.abs();
  const ArrayXXd stroke_before = (data.gp * data.d).abs() / w_given.abs();
  const double stroke_limit = stroke_before.maxCoeff();
  const double error_scale = error_before.maxCoeff();
  ArrayXd modulus_bound(C);
  for (int c = 0; c < C; ++c) {
    modulus_bound[c] = std::min(settings.margin, w_given.col(c).abs().minCoeff());
  }

  // The filter frequencies: given, or the largest peaks of the worst case's |S d|.
  if (settings.frequencies_hz.empty()) {
    const ArrayXd worst = error_before.rowwise().maxCoeff();
    // Only frequencies below Nyquist can hold a filter.
    const double nyquist = 0.5 / settings.sample_time_s;
    const Index usable = (data.freq_hz < nyquist * (1 - 1e-12)).count();
    settings.frequencies_hz = LargestPeaksHz(data.freq_hz.head(usable), worst.head(usable),
                                             settings.n_filters, settings.min_spacing_hz);
    settings.identified = true;
    if (settings.frequencies_hz.empty()) {
      return InvalidArgument("frequencies_hz", "empty, and |S d| has no peak to put a filter at");
    }
  }
  lti::ResonantFilter shape;
  for (double f : settings.frequencies_hz) shape.terms.push_back({f, settings.zeta_r, 0.0, 0.0});
  StatusOr<std::vector<lti::ResonantFilter::Basis>> bases =
      shape.Bases(data.freq_hz, settings.sample_time_s);
  if (!bases.ok()) return bases.status().WithFieldPrefix("frequencies_hz");

  ResonantDesign design(data, settings, *bases, stroke_limit, modulus_bound, error_scale, context);
  const int n = design.num_variables();
  ccp::Options options;
  options.max_iterations = settings.max_iterations;
  options.relative_tolerance = settings.tolerance;
  options.feasibility_tolerance = kFeasibilityTolerance;
  options.initial_trust_radius = settings.trust_region;
  options.max_trust_radius = std::max(1e3, settings.trust_region);
  options.min_trust_radius = std::min(1e-9, settings.trust_region);
  // |delta rho_1| <= r and |delta rho_2| / (2 zeta_r) <= r: both weights move the term's response
  // at w_i (rho_1 - j rho_2 / (2 zeta_r)) by at most r. gamma is free.
  options.trust_region_scale = VectorXd::Ones(n);
  for (int j = 1; j < design.num_rho(); j += 2) options.trust_region_scale[j] = 2 * settings.zeta_r;
  options.trust_region_scale[design.gamma_index()] = std::numeric_limits<double>::infinity();
  options.use_screening = !settings.full_grid;
  options.screening.initial_stride = std::max(50, design.grid_size() / 1000);
  options.screening.max_points_per_round = 400;
  // The seeds (SeedPoints) cover the neighbourhoods that matter; grid neighbours of violated
  // points only made the working sets larger (measured: 30 % more points, no fewer rounds).
  options.screening.neighbours = 0;
  options.screening.violation_tolerance = 1e-9;
  options.solver.backend = settings.backend;
  // 1e-8: at the default 1e-9 the native method ran into its iteration limit on the late
  // subproblems (three failed solves and trust-region cuts before the last steps), at no gain in
  // the design; an accepted step is checked against (6.14) itself anyway.
  options.solver.feasibility_tolerance = 1e-8;
  options.solver.gap_tolerance = 1e-8;
  if (std::string error; !options.IsValid(&error)) {
    return Status(StatusCode::kInternal, "ccp options: " + error);
  }

  VectorXd x = VectorXd::Zero(n);
  x[design.gamma_index()] = -design.Objective(x);  // = 1 by the scaling
  ccp::Summary summary;
  ccp::Solve(options, design, &x, &summary);
  if (context.cancelled()) return plugin::Context::Cancelled();

  // ---- results
  result->Clear();
  result->mutable_freq_hz()->Assign(request.freq_hz().begin(), request.freq_hz().end());
  for (double f : settings.frequencies_hz) result->add_filter_frequencies_hz(f);
  result->set_frequencies_identified(settings.identified);
  const char* actuator_names[2] = {"pzt", "vcm"};
  for (int a = 0; a < 2; ++a) {
    const VectorXd rho = design.Rho(x, a);
    lti::ResonantFilter filter = shape;
    v1::ResonantActuatorFilter* out = result->add_filters();
    out->set_actuator(actuator_names[a]);
    for (size_t i = 0; i < filter.terms.size(); ++i) {
      filter.terms[i].rho1 = rho[2 * static_cast<Index>(i)];
      filter.terms[i].rho2 = rho[2 * static_cast<Index>(i) + 1];
      v1::ResonantTermResult* t = out->add_terms();
      t->set_frequency_hz(filter.terms[i].frequency_hz);
      t->set_zeta(filter.terms[i].zeta);
      t->set_rho1(filter.terms[i].rho1);
      t->set_rho2(filter.terms[i].rho2);
    }
    StatusOr<v1::Filter> proto = lti::ToFilterProto(filter, data.freq_hz, settings.sample_time_s);
    if (!proto.ok())
      return proto.status().WithFieldPrefix(std::string("filters.") + actuator_names[a]);
    *out->mutable_filter() = std::move(*proto);
    out->mutable_filter()->mutable_discrete()->set_name(std::string("F_") + actuator_names[a]);
  }

  const Loops loops = design.Evaluate(x);
  const ArrayXXd abs_w = loops.w.abs();
  const ArrayXXd error_after = data.d.abs() / abs_w;
  const ArrayXXd stroke_after = (loops.lp * data.d).abs() / abs_w;
  const ArrayXXd phase_deg = (loops.w / w_given).arg().abs() * (180.0 / std::numbers::pi);
  const ArrayXd rms_weights =
      RmsWeights(data.freq_hz, settings.spectrum_bin_hz, 0.5 / settings.sample_time_s);
  for (int c = 0; c < C; ++c) {
    v1::ResonantCaseResult* out = result->add_cases();
    out->set_name(data.names[c]);
    out->set_worst_error_before_m(error_before.col(c).maxCoeff());
    Index k_worst;
    out->set_worst_error_after_m(error_after.col(c).maxCoeff(&k_worst));
    out->set_worst_error_after_hz(data.freq_hz[k_worst]);
    out->set_rms_error_before_m(Rms(rms_weights, error_before.col(c)));
    out->set_rms_error_after_m(Rms(rms_weights, error_after.col(c)));
    out->set_stroke_before_m(stroke_before.col(c).maxCoeff());
    out->set_stroke_after_m(stroke_after.col(c).maxCoeff());
    out->set_stroke_limit_m(stroke_limit);
    out->set_modulus_margin_before(w_given.col(c).abs().minCoeff());
    out->set_modulus_margin_after(abs_w.col(c).minCoeff());
    out->set_modulus_margin_bound(modulus_bound[c]);
    out->set_max_phase_deviation_deg(phase_deg.col(c).maxCoeff());
    if (!settings.omit_spectra) {
      for (int k = 0; k < K; ++k) {
        out->add_error_before_m(error_before(k, c));
        out->add_error_after_m(error_after(k, c));
        out->add_stroke_after_spectrum_m(stroke_after(k, c));
      }
    }
  }
  result->set_worst_error_before_m(error_scale);
  result->set_worst_error_after_m(error_after.maxCoeff());
  result->set_stroke_limit_m(stroke_limit);
  result->set_feasible(summary.feasible);
  const bool stopped_early = summary.termination != ccp::Termination::kConverged &&
                             summary.termination != ccp::Termination::kIterationLimit &&
                             summary.termination != ccp::Termination::kTrustRegionCollapsed;
  if (!summary.feasible || stopped_early) result->set_explanation(summary.message);
  result->set_ccp_termination(ccp::TerminationName(summary.termination));
  result->set_ccp_iterations(summary.iterations);
  for (const ccp::IterationLog& e : summary.log) {
    v1::ResonantCcpIteration* it = result->add_ccp_log();
    it->set_iteration(e.iteration);
    it->set_worst_error_m(e.objective < 0 ? -error_scale / e.objective : 0.0);
    it->set_violation(e.violation);
    it->set_accepted(e.accepted);
    it->set_trust_radius(e.trust_radius);
    it->set_step(e.step);
    it->set_solver_iterations(e.solver_iterations);
    it->set_solver_time_s(e.solver_time_s);
    it->set_working_set_size(e.working_set_size);
    it->set_screening_rounds(e.screening_rounds);
    it->set_solver_termination(conic::TerminationName(e.solver_termination));
    if (e.x.size() == n) {  // the candidate's terms, for checks of every iterate against (6.14)
      const VectorXd rho_pzt = design.Rho(e.x, 0), rho_vcm = design.Rho(e.x, 1);
      it->mutable_rho_pzt()->Assign(rho_pzt.data(), rho_pzt.data() + rho_pzt.size());
      it->mutable_rho_vcm()->Assign(rho_vcm.data(), rho_vcm.data() + rho_vcm.size());
    }
  }
  result->set_ccp_report(summary.FullReport());
  // The conic solves over all CCP iterations and screening rounds.
  result->mutable_solver()->set_solver(conic::BackendName(settings.backend));
  result->mutable_solver()->set_iterations(summary.solver_iterations);
  result->mutable_solver()->set_solve_time_s(summary.solver_time_s);
  result->mutable_solver()->set_termination(ccp::TerminationName(summary.termination));
  result->set_grid_points(K * C);
  result->set_design_time_s(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

  // ---- the report a person reads
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line,
                "resonant_filter: %d cases x %d points, %zu filters (%s), %s backend, %s\n", C, K,
                settings.frequencies_hz.size(),
                settings.identified ? "at the peaks of |S d|" : "given",
                conic::BackendName(settings.backend), summary.BriefReport().c_str());
  os << line << "filter frequencies [Hz]:";
  for (double f : settings.frequencies_hz) os << ' ' << f;
  os << "\nworst |e| over the cases: " << error_scale * 1e9 << " nm -> "
     << result->worst_error_after_m() * 1e9 << " nm; y_p,max " << stroke_limit * 1e9 << " nm\n";
  os << "case       max|e| before/after [nm]  RMS e before/after [nm]  stroke before/after [nm]  "
        "min|1+L| (bound)      phase dev [deg]\n";
  for (const v1::ResonantCaseResult& r : result->cases()) {
    std::snprintf(line, sizeof line,
                  "%-10s %8.4f %8.4f (%+5.1f%%)  %7.4f %7.4f (%+5.1f%%)  %8.4f %8.4f          "
                  "%.4f -> %.4f (%.4f)  %6.2f\n",
                  r.name().c_str(), r.worst_error_before_m() * 1e9, r.worst_error_after_m() * 1e9,
                  100 * (r.worst_error_after_m() / r.worst_error_before_m() - 1),
                  r.rms_error_before_m() * 1e9, r.rms_error_after_m() * 1e9,
                  100 * (r.rms_error_after_m() / r.rms_error_before_m() - 1),
                  r.stroke_before_m() * 1e9, r.stroke_after_m() * 1e9, r.modulus_margin_before(),
                  r.modulus_margin_after(), r.modulus_margin_bound(), r.max_phase_deviation_deg());
    os << line;
  }
  os << summary.FullReport();
  if (!result->explanation().empty()) os << "not converged: " << result->explanation() << "\n";
  result->set_report(os.str());
  return Status::Ok();
}

}  // namespace servotune::resonant_filter
