// The resonant-filter design problem (resonant_design.h).
#include "resonant_design.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>
#include <string>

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

// A point seeds the working set when its constraint is this close to active (tightness 1) at the
// iterate; 0.8 gave the fewest screening rounds per CCP iteration on the HDD benchmark.
constexpr double kSeedTightness = 0.8;

}  // namespace

ResonantDesign::ResonantDesign(const LoopData& data, const Settings& settings,
                               const std::vector<lti::ResonantFilter::Basis>& bases,
                               double stroke_limit, const ArrayXd& modulus_bound,
                               double error_scale, const plugin::Context& context)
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

VectorXd ResonantDesign::Rho(const VectorXd& x, int actuator) const {
  for (size_t j = 0; j < actuators_.size(); ++j) {
    if (actuators_[j] == actuator) {
      return x.segment(2 * n_filters_ * static_cast<Index>(j), 2 * n_filters_);
    }
  }
  return VectorXd::Zero(2 * n_filters_);
}

ArrayXcd ResonantDesign::FilterMinusOne(const VectorXd& x, int actuator) const {
  return (basis_ * Rho(x, actuator).cast<Complex>()).array();
}

Loops ResonantDesign::Evaluate(const VectorXd& x) const {
  const ArrayXcd fp1 = FilterMinusOne(x, 0), fv1 = FilterMinusOne(x, 1);
  Loops loops;
  loops.w = w_given_ + data_.gp.colwise() * fp1 + data_.gv.colwise() * fv1;
  loops.lp = data_.gp.colwise() * (1.0 + fp1);
  return loops;
}

double ResonantDesign::Objective(const VectorXd& x) {
  const Loops& loops = Cached(x);
  return -1.0 / (d_scaled_ / loops.w.abs()).maxCoeff();
}

double ResonantDesign::Violation(const VectorXd& x) {
  const Loops& loops = Cached(x);
  const ArrayXXd abs_w = loops.w.abs();
  double v = (((-abs_w).rowwise() + modulus_bound_.transpose()) / abs_w).maxCoeff();
  if (settings_.stroke_limit)
    v = std::max(v, ((loops.lp.abs() * d_stroke_ - abs_w) / abs_w).maxCoeff());
  if (settings_.phase_condition) {
    v = std::max(v, (-(w_given_.conjugate() * loops.w).real() / (abs_w_given_ * abs_w)).maxCoeff());
  }
  return std::max(0.0, v);
}

Status ResonantDesign::Convexify(const VectorXd& x_k, conic::Problem* subproblem) {
  std::vector<int> all(grid_size());
  std::iota(all.begin(), all.end(), 0);
  return ConvexifyOnPoints(x_k, all, subproblem);
}

Status ResonantDesign::ConvexifyOnPoints(const VectorXd& x_k, std::span<const int> points,
                                         conic::Problem* subproblem) {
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

void ResonantDesign::SubproblemViolation(const VectorXd& x_k, const VectorXd& x,
                                         Eigen::Ref<VectorXd> violation) {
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

std::vector<int> ResonantDesign::SeedPoints(const VectorXd& x_k) {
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

void ResonantDesign::Coefficients(int k, int c, Eigen::RowVectorXcd* coefficient) const {
  for (size_t j = 0; j < actuators_.size(); ++j) {
    const Complex g = actuators_[j] == 0 ? data_.gp(k, c) : data_.gv(k, c);
    coefficient->segment(2 * n_filters_ * static_cast<Index>(j), 2 * n_filters_) =
        g * basis_.row(k);
  }
}

const Loops& ResonantDesign::Cached(const VectorXd& x) {
  if (cached_x_.size() != x.size() || cached_x_ != x) {
    cached_ = Evaluate(x);
    cached_x_ = x;
  }
  return cached_;
}

void ResonantDesign::Linearise(const VectorXd& x_k) {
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

}  // namespace servotune::resonant_filter
