// The mode_shape method of mode_shape.h.
#include "mode_shape.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/tustin.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/text.h"

namespace servotune::mode_shape {

namespace {

using Complex = std::complex<double>;
constexpr double kPi = EIGEN_PI;
constexpr double kInf = std::numeric_limits<double>::infinity();

double Abs(Complex z) { return std::sqrt(z.real() * z.real() + z.imag() * z.imag()); }
double Db(double ratio) { return 20.0 * std::log10(ratio); }

// (23) for n = theta.size() + 1 entries into b: the one implementation ShapeFromAngles and the
// allocation-free cost share.
void ShapeFromAnglesInto(const double* theta, int n, double* b) {
  double p = 1.0;  // prod_{m <= j} cos t_m
  for (int j = 0; j < n - 1; ++j) {
    b[n - 1 - j] = p * std::sin(theta[j]);
    p *= std::cos(theta[j]);
  }
  b[0] = p;
}

}  // namespace

// ---- (23), (11) --------------------------------------------------------------------------------

Eigen::VectorXd ShapeFromAngles(const Eigen::VectorXd& theta_rad) {
  Eigen::VectorXd b(theta_rad.size() + 1);
  ShapeFromAnglesInto(theta_rad.data(), static_cast<int>(b.size()), b.data());
  return b;
}

Eigen::VectorXd AnglesFromShape(const Eigen::VectorXd& b_in) {
  Eigen::VectorXd b = b_in.normalized();
  if (b(0) < 0) b = -b;
  const int n = static_cast<int>(b.size());
  Eigen::VectorXd theta(n - 1);
  for (int j = 0; j < n - 1; ++j) theta(j) = std::atan2(b(n - 1 - j), b.head(n - 1 - j).norm());
  return theta;
}

Eigen::MatrixXd Transformation(const Eigen::VectorXd& b) {
  const int n = static_cast<int>(b.size());
  const double s = b(0) >= 0 ? 1.0 : -1.0;
  Eigen::VectorXd v = b;
  v(0) += s;
  const double beta = 2.0 / v.squaredNorm();
  Eigen::MatrixXd t = Eigen::MatrixXd::Identity(n, n) - beta * v * v.transpose();
  t.col(0) = b;
  return t;
}

// ---- J (22) ------------------------------------------------------------------------------------

ModeShapeCost::ModeShapeCost(const std::vector<Eigen::MatrixXcd>& lines, Side side) {
  for (const auto& h : lines) {
    lines_.push_back(side == Side::kInput ? Eigen::MatrixXcd(h) : Eigen::MatrixXcd(h.transpose()));
  }
  n_ = lines_.empty() ? 0 : static_cast<int>(lines_[0].cols());
  rows_ = lines_.empty() ? 0 : static_cast<int>(lines_[0].rows());
  b_.resize(n_);
  v_.resize(n_);
  hv_.resize(rows_);
}

double ModeShapeCost::operator()(const Eigen::VectorXd& theta) const {
  ShapeFromAnglesInto(theta.data(), n_, b_.data());
  return AtUnitShape(b_.data());
}

double ModeShapeCost::AtShape(const Eigen::VectorXd& b) const {
  b_ = b.normalized();
  return AtUnitShape(b_.data());
}

double ModeShapeCost::AtUnitShape(const double* b) const {
  // Columns l >= 2 of M = H [b, Q e_2, ..., Q e_n] with the Householder Q of Transformation():
  // H Q e_l = H e_l - beta v_l (H v), beta = 2 / |v|^2 = 1 / (1 + |b_1|) for a unit b.
  const double s = b[0] >= 0 ? 1.0 : -1.0;
  for (int j = 0; j < n_; ++j) v_(j) = b[j];
  v_(0) += s;
  const double beta = 1.0 / (1.0 + std::abs(b[0]));
  double j_cost = 0.0;
  for (const Eigen::MatrixXcd& line : lines_) {
    const Complex* data = line.data();  // column-major, rows_ x n_
    for (int k = 0; k < rows_; ++k) hv_(k) = 0.0;
    for (int l = 0; l < n_; ++l) {
      const Complex* column = data + static_cast<ptrdiff_t>(l) * rows_;
      for (int k = 0; k < rows_; ++k) hv_(k) += column[k] * v_(l);
    }
    for (int l = 1; l < n_; ++l) {
      const Complex* column = data + static_cast<ptrdiff_t>(l) * rows_;
      const double coefficient = beta * v_(l);
      for (int k = 0; k < rows_; ++k) j_cost += Abs(column[k] - coefficient * hv_(k));  // (22)
    }
  }
  return j_cost;
}

ga::NelderMeadOptions ModeShapeOptions::DefaultRefinement() {
  ga::NelderMeadOptions options;
  options.initial_step = 0.02;  // rad: about the GA's resolution after 20 generations
  options.x_tolerance = 1e-9;
  options.cost_tolerance = 0.0;
  options.max_evaluations = 600;
  return options;
}

ModeShapeEstimate EstimateModeShape(const ModeShapeCost& cost, const ModeShapeOptions& options) {
  ModeShapeEstimate estimate;
  const int n = cost.size();
  Eigen::VectorXd theta;
  if (n == 1) {
    theta.resize(0);
  } else {
    ga::Solve(options.ga, std::cref(cost), Eigen::VectorXd::Constant(n - 1, -kPi),
              Eigen::VectorXd::Constant(n - 1, kPi), &estimate.search);
    theta = estimate.search.x;
    if (options.refine && estimate.search.IsSolutionUsable()) {
      ga::NelderMead(options.nelder_mead, std::cref(cost), theta, {}, {}, &estimate.refinement);
      if (estimate.refinement.IsSolutionUsable() &&
          estimate.refinement.cost <= estimate.search.cost) {
        theta = estimate.refinement.x;
      }
      estimate.refined = true;
    }
  }
  estimate.shape = ShapeFromAngles(theta);
  if (estimate.shape(0) < 0) estimate.shape = -estimate.shape;
  estimate.angles_rad = AnglesFromShape(estimate.shape);
  estimate.cost = cost.AtShape(estimate.shape);
  estimate.cost_axis_aligned = kInf;
  for (int j = 0; j < n; ++j) {
    const double c = cost.AtShape(Eigen::VectorXd::Unit(n, j));
    if (c < estimate.cost_axis_aligned) {
      estimate.cost_axis_aligned = c;
      estimate.best_axis = j;
    }
  }
  return estimate;
}

// ---- lines
// ---------------------------------------------------------------------------------------

namespace {
// The grid line nearest to f in log f (the grid is strictly increasing).
int NearestIndex(const Eigen::ArrayXd& freq_hz, double f) {
  const double* begin = freq_hz.data();
  const double* end = begin + freq_hz.size();
  const int upper = static_cast<int>(std::lower_bound(begin, end, f) - begin);
  if (upper == 0) return 0;
  if (upper == freq_hz.size()) return upper - 1;
  return std::log(freq_hz(upper) / f) < std::log(f / freq_hz(upper - 1)) ? upper : upper - 1;
}
}  // namespace

ModeLines SelectLines(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXd& norm, double target_hz,
                      int lines) {
  const int grid = static_cast<int>(freq_hz.size());
  const int centre = NearestIndex(freq_hz, target_hz);
  int top = centre;
  for (int k = std::max(0, centre - 2); k <= std::min(grid - 1, centre + 2); ++k) {
    if (norm(k) > norm(top)) top = k;
  }
  ModeLines selected;
  selected.peak_hz = freq_hz(top);
  if (top > 0 && top + 1 < grid && norm(top - 1) > 0 && norm(top + 1) > 0) {
    // The vertex of the parabola through (log f, log ||H||) at the three lines.
    const double x0 = std::log(freq_hz(top - 1)), x1 = std::log(freq_hz(top)),
                 x2 = std::log(freq_hz(top + 1));
    const double y0 = std::log(norm(top - 1)), y1 = std::log(norm(top)),
                 y2 = std::log(norm(top + 1));
    const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
    const double curvature = (d12 - d01) / (x2 - x0);
    if (curvature < 0) {
      // d01 is the slope at the midpoint of x0, x1: y'(x) = d01 + 2 curvature (x - (x0 + x1) / 2).
      const double vertex = 0.5 * (x0 + x1) - d01 / (2.0 * curvature);
      selected.peak_hz = std::exp(std::clamp(vertex, x0, x2));
    }
  }
  // The n lines nearest to the peak (in log f), in grid order.
  std::vector<int> order(grid);
  for (int k = 0; k < grid; ++k) order[k] = k;
  const double peak = selected.peak_hz;
  const int n = std::min(lines, grid);
  std::partial_sort(order.begin(), order.begin() + n, order.end(), [&](int a, int b) {
    return std::abs(std::log(freq_hz(a) / peak)) < std::abs(std::log(freq_hz(b) / peak));
  });
  selected.index.assign(order.begin(), order.begin() + n);
  std::sort(selected.index.begin(), selected.index.end());
  return selected;
}

std::vector<Eigen::MatrixXcd> RemoveBackground(std::vector<Eigen::MatrixXcd> lines) {
  if (lines.size() < 2) return lines;
  Eigen::MatrixXcd mean = Eigen::MatrixXcd::Zero(lines[0].rows(), lines[0].cols());
  for (const auto& h : lines) mean += h;
  mean /= static_cast<double>(lines.size());
  for (auto& h : lines) h -= mean;
  return lines;
}

// ---- the loop and its notches -----------------------------------------------------------------

namespace {

// N(.) of (14) with equal frequencies at every grid point, as N = (P + zeta_num Q) / (P +
// zeta_den Q): continuous P = s^2 + w^2, Q = 2 w s at s = j 2 pi f; discrete (Tustin with the
// constant c pre-warped at w, times (1 + z^-1)^2): P = c^2 (1 - q)^2 + w^2 (1 + q)^2,
// Q = 2 w c (1 - q^2), q = z^-1 = exp(-j 2 pi f T). Affine in the dampings: cheap to re-evaluate.
struct NotchSite {
  double frequency_hz = 0.0;
  Eigen::ArrayXcd p, q;
  Complex At(int k, double zeta_num, double zeta_den) const {
    return (p(k) + zeta_num * q(k)) / (p(k) + zeta_den * q(k));
  }
};

StatusOr<NotchSite> MakeNotchSite(double frequency_hz, const Eigen::ArrayXd& freq_hz,
                                  double sample_time_s) {
  NotchSite site;
  site.frequency_hz = frequency_hz;
  const double w = 2.0 * kPi * frequency_hz;
  const int k_points = static_cast<int>(freq_hz.size());
  site.p.resize(k_points);
  site.q.resize(k_points);
  if (sample_time_s == 0.0) {
    for (int k = 0; k < k_points; ++k) {
      const Complex s(0.0, 2.0 * kPi * freq_hz(k));
      site.p(k) = s * s + w * w;
      site.q(k) = 2.0 * w * s;
    }
    return site;
  }
  StatusOr<double> c = lti::TustinConstant(sample_time_s, frequency_hz);
  if (!c.ok()) return c.status();
  for (int k = 0; k < k_points; ++k) {
    const Complex q = std::polar(1.0, -2.0 * kPi * freq_hz(k) * sample_time_s);
    site.p(k) = *c * *c * (1.0 - q) * (1.0 - q) + w * w * (1.0 + q) * (1.0 + q);
    site.q(k) = 2.0 * w * *c * (1.0 - q * q);
  }
  return site;
}

// The eigenvalues' smallest |1 + lambda| of a square matrix (closed form for 1 x 1 and 2 x 2).
class ReturnDistance {
 public:
  explicit ReturnDistance(int n) : n_(n), solver_(n) {}
  double operator()(const Eigen::MatrixXcd& l) {
    if (n_ == 1) return Abs(1.0 + l(0, 0));
    if (n_ == 2) {
      const Complex half_trace = 0.5 * (l(0, 0) + l(1, 1));
      const Complex det = l(0, 0) * l(1, 1) - l(0, 1) * l(1, 0);
      const Complex root = std::sqrt(half_trace * half_trace - det);
      return std::min(Abs(1.0 + half_trace + root), Abs(1.0 + half_trace - root));
    }
    solver_.compute(l, false);
    return (solver_.eigenvalues().array() + 1.0).abs().minCoeff();
  }

 private:
  int n_;
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> solver_;
};

// The loop L = A_k D_k B_k at each grid point, D_k = prod_i (I + (N_i - 1) d_i d_i^T): the
// directional notches between A = T_y H and B = T_u C (input side, d = b_i) or between A = T_y
// and B = H T_u C (output side, d = c_i) (H 16, 20).
struct DirectionalLoop {
  std::vector<Eigen::MatrixXcd> a, b;  // r x n_d, n_d x r per grid point
  std::vector<Eigen::VectorXd> directions;
  int r = 0, n_d = 0;

  // L at grid point k with the notch values n[i] at k; scratch ad (r x n_d), ad_d (r) reused.
  void LoopAt(int k, const Complex* n, Eigen::MatrixXcd* ad, Eigen::VectorXcd* ad_d,
              Eigen::MatrixXcd* l) const {
    *ad = a[k];
    for (size_t i = 0; i < directions.size(); ++i) {
      const Eigen::VectorXd& d = directions[i];
      const Complex gain = n[i] - 1.0;
      for (int row = 0; row < r; ++row) {
        Complex sum = 0.0;
        for (int j = 0; j < n_d; ++j) sum += (*ad)(row, j) * d(j);
        (*ad_d)(row) = gain * sum;
      }
      for (int j = 0; j < n_d; ++j) {
        for (int row = 0; row < r; ++row) (*ad)(row, j) += (*ad_d)(row)*d(j);
      }
    }
    l->noalias() = *ad * b[k];
  }
};

// The notch tuning: variables per notch x = (ln zeta_den, ln(zeta_den / zeta_num)), i.e. width
// and depth; cost sum_i [20 log10(zeta_den / zeta_num) + 20 log10(zeta_den / zeta_min)] (depth
// in dB plus width in dB above the narrowest allowed); constraint: distance(k) >= radius at every
// grid point k, where distance(k) = min |1 + lambda(L(j w_k))| for the notch values at k. Solved
// by Nelder-Mead on the exact penalty cost + weight * max(0, radius - min_k distance), on an active
// subset of the grid that grows with the points the full grid finds violated (screening).
constexpr double kZetaMin = 1e-3;
constexpr double kZetaMax = 1.0;
constexpr double kDepthMaxNepers = 9.21;  // 80 dB

struct TunedNotches {
  std::vector<double> zeta_num, zeta_den;
  double min_distance = -kInf;  // on the full grid
  int min_distance_index = -1;
  bool feasible = false;
  ga::NelderMeadSummary summary;
  int rounds = 0;
  int active_points = 0;
};

using DistanceAt = std::function<double(int k, const Complex* notch_values)>;

double NotchCost(const Eigen::VectorXd& x) {
  double c = 0.0;
  for (int i = 0; i < x.size() / 2; ++i) {
    c += 20.0 / std::log(10.0) * (x(2 * i + 1) + x(2 * i) - std::log(kZetaMin));
  }
  return c;
}

TunedNotches TuneNotches(const std::vector<NotchSite>& sites, const DistanceAt& distance_at,
                         std::vector<int> active, int grid_points, double radius) {
  TunedNotches tuned;
  const int m = static_cast<int>(sites.size());
  std::vector<Complex> values(m);
  auto min_distance = [&](const Eigen::VectorXd& x, const std::vector<int>& points, int* where) {
    double worst = kInf;
    for (int k : points) {
      for (int i = 0; i < m; ++i) {
        const double zeta_den = std::exp(x(2 * i));
        values[i] = sites[i].At(k, zeta_den * std::exp(-x(2 * i + 1)), zeta_den);
      }
      const double d = distance_at(k, values.data());
      if (d < worst) {
        worst = d;
        if (where) *where = k;
      }
    }
    return worst;
  };
  std::vector<int> all(grid_points);
  for (int k = 0; k < grid_points; ++k) all[k] = k;
  if (m == 0) {
    tuned.min_distance = min_distance(Eigen::VectorXd(), all, &tuned.min_distance_index);
    tuned.feasible = tuned.min_distance >= radius;
    return tuned;
  }

  Eigen::VectorXd lower(2 * m), upper(2 * m);
  for (int i = 0; i < m; ++i) {
    lower.segment<2>(2 * i) << std::log(kZetaMin), 0.0;
    upper.segment<2>(2 * i) << std::log(kZetaMax), kDepthMaxNepers;
  }
  // Starting points from gentle to strong, all notches alike; the first feasible one, else the one
  // that comes closest.
  const double starts[][2] = {{0.05, 20.0}, {0.1, 30.0}, {0.2, 40.0}, {0.4, 60.0}};
  Eigen::VectorXd x(2 * m), best_start(2 * m);
  double best_start_distance = -kInf;
  for (const auto& start : starts) {
    for (int i = 0; i < m; ++i) {
      x.segment<2>(2 * i) << std::log(start[0]), start[1] / 20.0 * std::log(10.0);
    }
    const double d = min_distance(x, active, nullptr);
    if (d > best_start_distance) {
      best_start_distance = d;
      best_start = x;
    }
    if (d >= radius) break;
  }
  x = best_start;

  const double weight = 1e4;  // cost units (dB) per unit of distance inside the circle
  constexpr int kMaxRounds = 5;
  for (int round = 1; round <= kMaxRounds; ++round) {
    tuned.rounds = round;
    Eigen::VectorXd best_feasible;
    double best_feasible_cost = kInf;
    auto penalised = [&](const Eigen::VectorXd& y) {
      const double d = min_distance(y, active, nullptr);
      const double c = NotchCost(y);
      if (d >= radius && c < best_feasible_cost) {
        best_feasible_cost = c;
        best_feasible = y;
      }
      return c + weight * std::max(0.0, radius - d);
    };
    ga::NelderMeadOptions options;
    options.initial_step = 0.3;
    options.x_tolerance = 1e-3;  // 0.1 % of a damping: far below what matters
    options.cost_tolerance = 1e-3;
    options.max_evaluations = 250 * m + 250;
    ga::NelderMead(options, penalised, x, lower, upper, &tuned.summary);
    // Restart once from the end point: Nelder-Mead on a kinked cost can stall at the boundary.
    ga::NelderMeadSummary restart;
    ga::NelderMead(options, penalised, tuned.summary.x, lower, upper, &restart);
    restart.evaluations += tuned.summary.evaluations;
    restart.iterations += tuned.summary.iterations;
    restart.initial_cost = tuned.summary.initial_cost;
    tuned.summary = restart;
    x = best_feasible.size() > 0 ? best_feasible : tuned.summary.x;
    // Check on the whole grid; add what is violated (and its neighbours) to the active set.
    int where = -1;
    const double full = min_distance(x, all, &where);
    tuned.min_distance = full;
    tuned.min_distance_index = where;
    tuned.feasible = full >= radius * (1.0 - 1e-9);
    if (tuned.feasible || best_feasible.size() == 0) break;
    std::vector<int> added;
    for (int k = 0; k < grid_points; ++k) {
      if (std::binary_search(active.begin(), active.end(), k)) continue;
      if (min_distance(x, {k}, nullptr) < radius) {
        for (int j = std::max(0, k - 2); j <= std::min(grid_points - 1, k + 2); ++j)
          added.push_back(j);
      }
    }
    active.insert(active.end(), added.begin(), added.end());
    std::sort(active.begin(), active.end());
    active.erase(std::unique(active.begin(), active.end()), active.end());
  }
  tuned.active_points = static_cast<int>(active.size());
  for (int i = 0; i < m; ++i) {
    const double zeta_den = std::exp(x(2 * i));
    tuned.zeta_den.push_back(zeta_den);
    tuned.zeta_num.push_back(zeta_den * std::exp(-x(2 * i + 1)));
  }
  return tuned;
}

// ---- validation --------------------------------------------------------------------------------

StatusOr<Eigen::MatrixXd> MatrixFromProto(const v1::RealMatrix& proto, const std::string& field) {
  if (proto.rows() == 0 || proto.cols() == 0) {
    return InvalidArgument(field + ".rows", Format("%u x %u is empty", proto.rows(), proto.cols()));
  }
  const size_t expected = static_cast<size_t>(proto.rows()) * proto.cols();
  if (static_cast<size_t>(proto.data_size()) != expected) {
    return InvalidArgument(
        field + ".data", Format("has %d entries, rows x cols = %zu", proto.data_size(), expected));
  }
  Eigen::MatrixXd m(proto.rows(), proto.cols());
  for (int i = 0; i < proto.data_size(); ++i) {
    if (!std::isfinite(proto.data(i))) {
      return InvalidArgument(field + Format(".data[%d]", i),
                             Format("%g is not finite", proto.data(i)));
    }
    m(i / proto.cols(), i % proto.cols()) = proto.data(i);
  }
  return m;
}

void MatrixToProto(const Eigen::MatrixXd& m, v1::RealMatrix* proto) {
  proto->set_rows(static_cast<uint32_t>(m.rows()));
  proto->set_cols(static_cast<uint32_t>(m.cols()));
  for (int i = 0; i < m.rows(); ++i) {
    for (int j = 0; j < m.cols(); ++j) proto->add_data(m(i, j));
  }
}

void FillSummary(const ga::Summary& s, v1::SolverSummary* proto) {
  proto->set_solver("ga");
  proto->set_termination(ga::TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.generations);
  proto->set_objective(s.cost);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}

void FillSummary(const ga::NelderMeadSummary& s, v1::SolverSummary* proto) {
  proto->set_solver("nelder_mead");
  proto->set_termination(ga::TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.iterations);
  proto->set_objective(s.cost);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}

Status FillNotch(double frequency_hz, double zeta_num, double zeta_den,
                 const Eigen::ArrayXd& freq_hz, double sample_time_s, v1::ModeShapeNotch* proto) {
  proto->set_frequency_hz(frequency_hz);
  proto->set_zeta_num(zeta_num);
  proto->set_zeta_den(zeta_den);
  proto->set_depth_db(-Db(zeta_num / zeta_den));
  StatusOr<v1::Filter> filter = lti::ToFilterProto(
      lti::NotchFilter::AtFrequency(frequency_hz, zeta_num, zeta_den), freq_hz, sample_time_s);
  if (!filter.ok()) return filter.status();
  *proto->mutable_filter() = std::move(*filter);
  return Status::Ok();
}

}  // namespace

// ---- Design ------------------------------------------------------------------------------------

Status Design(const v1::ModeShapeRequest& request, v1::ModeShapeResult* result,
              const plugin::Context& context) {
  const auto start = Clock::now();
  result->Clear();
  // Inputs.
  if (!request.has_plant()) return InvalidArgument("plant", "missing");
  if (!request.has_controller()) return InvalidArgument("controller", "missing");
  StatusOr<frf::Frf> plant = frf::FromProto(request.plant());
  if (!plant.ok()) return plant.status().WithFieldPrefix("plant");
  StatusOr<frf::Frf> controller = frf::FromProto(request.controller());
  if (!controller.ok()) return controller.status().WithFieldPrefix("controller");
  if (Status s = frf::SameGrid(*plant, *controller, "plant", "controller"); !s.ok()) return s;
  const int n_o = plant->outputs, n_i = plant->inputs, grid = plant->points();
  const Side side = request.side() == v1::ModeShapeRequest::OUTPUT ? Side::kOutput : Side::kInput;
  const int n_d = side == Side::kInput ? n_i : n_o;
  if (n_d < 2) {
    return InvalidArgument(side == Side::kInput ? "plant.inputs" : "plant.outputs",
                           Format("%d: a mode shape needs at least 2 entries on this side", n_d));
  }
  Eigen::MatrixXd t_u = Eigen::MatrixXd::Identity(n_i, n_i);
  Eigen::MatrixXd t_y = Eigen::MatrixXd::Identity(n_o, n_o);
  if (request.has_t_u()) {
    auto m = MatrixFromProto(request.t_u(), "t_u");
    if (!m.ok()) return m.status();
    t_u = *m;
  }
  if (request.has_t_y()) {
    auto m = MatrixFromProto(request.t_y(), "t_y");
    if (!m.ok()) return m.status();
    t_y = *m;
  }
  if (t_u.rows() != n_i) {
    return InvalidArgument(
        "t_u.rows", Format("%d, the plant has %d inputs", static_cast<int>(t_u.rows()), n_i));
  }
  if (t_y.cols() != n_o) {
    return InvalidArgument(
        "t_y.cols", Format("%d, the plant has %d outputs", static_cast<int>(t_y.cols()), n_o));
  }
  const int r = static_cast<int>(t_u.cols());
  if (t_y.rows() != r) {
    return InvalidArgument("t_y.rows", Format("%d, t_u has %d columns (the decoupled loops)",
                                              static_cast<int>(t_y.rows()), r));
  }
  // A singular decoupling has no decoupled loops to close: say so here, not as an infeasible
  // design.
  for (const auto& [name, m] : {std::pair<const char*, const Eigen::MatrixXd*>{"t_u", &t_u},
                                std::pair<const char*, const Eigen::MatrixXd*>{"t_y", &t_y}}) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(*m);
    const Eigen::VectorXd& sigma = svd.singularValues();
    if (sigma.size() == 0 || !(sigma(sigma.size() - 1) > 1e-12 * sigma(0))) {
      return InvalidArgument(name, Format("is singular (singular values %.3g ... %.3g): the "
                                          "decoupled loops must be independent",
                                          sigma.size() ? sigma(0) : 0.0,
                                          sigma.size() ? sigma(sigma.size() - 1) : 0.0));
    }
  }
  if (controller->outputs != r || controller->inputs != r) {
    return InvalidArgument("controller.outputs",
                           Format("%d x %d, the decoupled loop needs %d x %d", controller->outputs,
                                  controller->inputs, r, r));
  }
  const Eigen::ArrayXd& freq = plant->freq_hz;
  for (int i = 0; i < request.mode_frequencies_hz_size(); ++i) {
    const double f = request.mode_frequencies_hz(i);
    const std::string field = Format("mode_frequencies_hz[%d]", i);
    if (!std::isfinite(f) || f < freq(0) || f > freq(grid - 1)) {
      return InvalidArgument(
          field, Format("%g is not within the grid [%g, %g] Hz", f, freq(0), freq(grid - 1)));
    }
    if (i > 0 && f <= request.mode_frequencies_hz(i - 1)) {
      return InvalidArgument(field, Format("%g is not greater than the previous %g", f,
                                           request.mode_frequencies_hz(i - 1)));
    }
  }
  const int lines = request.lines_per_mode() == 0 ? 9 : static_cast<int>(request.lines_per_mode());
  if (lines > grid || lines > 1000) {
    return InvalidArgument("lines_per_mode",
                           Format("%d exceeds the %d grid points (or 1000)", lines, grid));
  }
  const double radius = request.circle_radius() == 0.0 ? 0.5 : request.circle_radius();
  if (!std::isfinite(radius) || radius < 0.0) {
    return InvalidArgument("circle_radius", Format("%g is not a finite value >= 0", radius));
  }
  double sample_time_s = request.sample_time_s();
  if (!std::isfinite(sample_time_s) || sample_time_s < 0.0) {
    return InvalidArgument("sample_time_s", Format("%g is not a finite value >= 0", sample_time_s));
  }
  if (sample_time_s == 0.0) sample_time_s = controller->sample_time_s;
  if (sample_time_s == 0.0) sample_time_s = plant->sample_time_s;
  ModeShapeOptions options;
  if (request.ga().population() != 0)
    options.ga.population = static_cast<int>(request.ga().population());
  if (request.ga().generations() != 0)
    options.ga.generations = static_cast<int>(request.ga().generations());
  options.ga.seed = request.ga().seed();
  if (options.ga.population < 2 || options.ga.population > 100000) {
    return InvalidArgument("ga.population",
                           Format("%u is not in [2, 100000]", request.ga().population()));
  }
  if (options.ga.generations < 1 || options.ga.generations > 10000 ||
      static_cast<double>(options.ga.population) * options.ga.generations > 1e7) {
    return InvalidArgument("ga.generations",
                           Format("%u is not in [1, 10000] or population x generations exceeds "
                                  "1e7 evaluations per mode",
                                  request.ga().generations()));
  }
  options.refine = !request.has_refine() || request.refine();

  // The loop pieces per grid point (H 16 / 20).
  DirectionalLoop loop;
  loop.r = r;
  loop.n_d = n_d;
  loop.a.resize(grid);
  loop.b.resize(grid);
  std::vector<Eigen::MatrixXcd> h(grid), decoupled(grid), c(grid);
  for (int k = 0; k < grid; ++k) {
    h[k] = plant->at(k);
    c[k] = controller->at(k);
    decoupled[k] = t_y * h[k] * t_u;  // H_d (10)
    if (side == Side::kInput) {
      loop.a[k] = t_y * h[k];
      loop.b[k] = t_u * c[k];
    } else {
      loop.a[k] = t_y.cast<Complex>();
      loop.b[k] = h[k] * t_u * c[k];
    }
  }
  Eigen::ArrayXd plant_norm(grid);
  for (int k = 0; k < grid; ++k) plant_norm(k) = h[k].norm();
  ReturnDistance return_distance(r);
  Eigen::VectorXd base_distance(grid);
  for (int k = 0; k < grid; ++k) base_distance(k) = return_distance(decoupled[k] * c[k]);

  // 1. The target modes.
  std::vector<double> targets(request.mode_frequencies_hz().begin(),
                              request.mode_frequencies_hz().end());
  std::string explanation;
  if (targets.empty()) {
    // Resonances: local maxima of ||H(j w_k)||_F that stand out of their surroundings (at least
    // 6 dB above the norm 5 % below and 5 % above: a ripple of measurement noise does not).
    // Violations: runs of grid points with |1 + lambda| < r, runs less than 5 % apart merged.
    // Each run is assigned the strongest resonance within [f_lo / 1.25, 1.25 f_hi] (a lightly
    // damped mode's loci loop can leave the circle's side of -1 a little above or below its peak).
    const Eigen::ArrayXd& norm = plant_norm;
    std::vector<int> peaks;
    for (int k = 1; k + 1 < grid; ++k) {
      if (!(norm(k) > norm(k - 1) && norm(k) >= norm(k + 1))) continue;
      const double below = norm(NearestIndex(freq, freq(k) / 1.05));
      const double above = norm(NearestIndex(freq, freq(k) * 1.05));
      if (norm(k) >= 2.0 * std::max(below, above)) peaks.push_back(k);
    }
    std::vector<int> chosen;
    for (int k = 0; k < grid;) {
      if (base_distance(k) >= radius) {
        ++k;
        continue;
      }
      int end = k;
      for (int next = k + 1; next < grid && freq(next) <= freq(end) * 1.05; ++next) {
        if (base_distance(next) < radius) end = next;
      }
      int best = -1;
      for (int p : peaks) {
        if (freq(p) >= freq(k) / 1.25 && freq(p) <= freq(end) * 1.25 &&
            (best < 0 || norm(p) > norm(best))) {
          best = p;
        }
      }
      if (best >= 0) {
        chosen.push_back(best);
      } else {
        explanation += Format(
            "The loci enter the circle at %.4g-%.4g Hz where the plant has no "
            "resonance: no notch is placed there. ",
            freq(k), freq(end));
      }
      k = end + 1;
    }
    std::sort(chosen.begin(), chosen.end());
    chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
    for (int p : chosen) targets.push_back(freq(p));
  }
  const int modes = static_cast<int>(targets.size());
  if (sample_time_s > 0.0) {
    for (int i = 0; i < modes; ++i) {
      if (targets[i] >= 0.5 / sample_time_s) {
        return InvalidArgument(request.mode_frequencies_hz_size() > 0
                                   ? Format("mode_frequencies_hz[%d]", i)
                                   : std::string("sample_time_s"),
                               Format("%g Hz is not below the Nyquist frequency %g Hz of "
                                      "sample_time_s %g",
                                      targets[i], 0.5 / sample_time_s, sample_time_s));
      }
    }
  }

  // 2. Mode shapes.
  std::vector<NotchSite> sites;
  std::vector<ModeShapeEstimate> estimates;
  for (int i = 0; i < modes; ++i) {
    if (context.cancelled()) return plugin::Context::Cancelled();
    const ModeLines selected = SelectLines(freq, plant_norm, targets[i], lines);
    std::vector<Eigen::MatrixXcd> at_lines;
    v1::ModeShapeMode* mode = result->add_modes();
    for (int k : selected.index) {
      at_lines.push_back(h[k]);
      mode->add_line_frequencies_hz(freq(k));
    }
    const ModeShapeCost cost(RemoveBackground(at_lines), side);
    ModeShapeEstimate estimate = EstimateModeShape(cost, options);
    mode->set_frequency_hz(selected.peak_hz);
    mode->set_target_frequency_hz(targets[i]);
    for (double t : estimate.angles_rad) mode->add_angles_deg(t * 180.0 / kPi);
    for (double e : estimate.shape) mode->add_mode_shape(e);
    mode->set_cost(estimate.cost);
    mode->set_cost_axis_aligned(estimate.cost_axis_aligned);
    mode->set_best_axis(static_cast<uint32_t>(estimate.best_axis));
    const Eigen::MatrixXd t = Transformation(estimate.shape);
    MatrixToProto(side == Side::kInput ? t : Eigen::MatrixXd(t.transpose()),
                  mode->mutable_transformation());
    // The resonance left outside the first column (row) of M: on the lines J uses (the
    // background removed when there are several), column norms over the lines and the rows.
    const std::vector<Eigen::MatrixXcd> resonant = RemoveBackground(at_lines);
    Eigen::ArrayXd column_m = Eigen::ArrayXd::Zero(n_d), column_h = Eigen::ArrayXd::Zero(n_d);
    for (const Eigen::MatrixXcd& line : resonant) {
      const Eigen::MatrixXcd hk = side == Side::kInput ? line : Eigen::MatrixXcd(line.transpose());
      column_m += (hk * t).colwise().squaredNorm().transpose().array();
      column_h += hk.colwise().squaredNorm().transpose().array();
    }
    const double others = column_m.tail(n_d - 1).sqrt().maxCoeff();
    mode->set_other_columns_db(Db(others / std::sqrt(column_m(0))));
    mode->set_removed_from_other_columns_db(Db(others / column_h.sqrt().maxCoeff()));
    FillSummary(estimate.search, mode->mutable_search());
    if (estimate.refined) {
      FillSummary(estimate.refinement, mode->mutable_refinement());
    } else {
      mode->mutable_refinement()->set_solver("nelder_mead");
      mode->mutable_refinement()->set_termination("skipped");
    }
    StatusOr<NotchSite> site = MakeNotchSite(selected.peak_hz, freq, sample_time_s);
    if (!site.ok()) return site.status().WithFieldPrefix(Format("modes[%d].notch", i));
    sites.push_back(std::move(*site));
    loop.directions.push_back(estimate.shape);
    estimates.push_back(std::move(estimate));
    context.Report(0.5 * (i + 1) / modes, i + 1, estimates.back().cost,
                   Format("mode %d of %d at %.4g Hz", i + 1, modes, selected.peak_hz));
  }

  // 3. The directional notches, all tuned together. Active set: where the loop without notches
  // comes within 1.5 r of -1, and a band of +-20 % around each mode; the screening adds what the
  // whole grid finds violated.
  std::vector<int> active;
  for (int k = 0; k < grid; ++k) {
    bool near_mode = false;
    for (double f : targets) near_mode = near_mode || (freq(k) > f / 1.2 && freq(k) < f * 1.2);
    if (near_mode || base_distance(k) < 1.5 * radius) active.push_back(k);
  }
  Eigen::MatrixXcd ad(r, n_d), l(r, r);
  Eigen::VectorXcd ad_d(r);
  DistanceAt directional = [&](int k, const Complex* n) {
    loop.LoopAt(k, n, &ad, &ad_d, &l);
    return return_distance(l);
  };
  if (context.cancelled()) return plugin::Context::Cancelled();
  const TunedNotches tuned = TuneNotches(sites, directional, active, grid, radius);

  // 4. The conventional design: per decoupled loop j, a notch per mode in its channel, tuned on the
  // SISO loop (H_d)_jj N_j C_jj (with a diagonal C: the loop seen when the others are open).
  std::vector<TunedNotches> conventional(r);
  for (int j = 0; j < r; ++j) {
    DistanceAt siso = [&](int k, const Complex* n) {
      Complex notch = 1.0;
      for (int i = 0; i < modes; ++i) notch *= n[i];
      Complex l_jj = 0.0;
      for (int q = 0; q < r; ++q)
        l_jj += decoupled[k](j, q) * (q == j ? notch : Complex(1.0)) * c[k](q, j);
      return Abs(1.0 + l_jj);
    };
    conventional[j] = TuneNotches(sites, siso, active, grid, radius);
  }
  context.Report(0.95, modes + 1, tuned.min_distance, "notches tuned");

  // The loops, evaluated through the SDK's loci (independent of the tuner's own distance).
  frf::Frf before(freq, r, r), after(freq, r, r), conventional_loop(freq, r, r);
  std::vector<Complex> values(modes);
  for (int k = 0; k < grid; ++k) {
    before.set(k, decoupled[k] * c[k]);
    for (int i = 0; i < modes; ++i)
      values[i] = sites[i].At(k, tuned.zeta_num[i], tuned.zeta_den[i]);
    loop.LoopAt(k, values.data(), &ad, &ad_d, &l);
    after.set(k, l);
    Eigen::VectorXcd channel = Eigen::VectorXcd::Ones(r);
    for (int j = 0; j < r; ++j) {
      for (int i = 0; i < modes; ++i) {
        channel(j) *= sites[i].At(k, conventional[j].zeta_num[i], conventional[j].zeta_den[i]);
      }
    }
    conventional_loop.set(k, decoupled[k] * channel.asDiagonal() * c[k]);
  }
  auto d_before = mimo::MinimumLociDistance(before);
  auto d_after = mimo::MinimumLociDistance(after);
  auto d_conventional = mimo::MinimumLociDistance(conventional_loop);
  if (!d_before.ok()) return d_before.status();
  if (!d_after.ok()) return d_after.status();
  if (!d_conventional.ok()) return d_conventional.status();

  // The result.
  result->set_side(side == Side::kInput ? "input" : "output");
  result->set_seed(options.ga.seed);
  result->set_population(static_cast<uint32_t>(options.ga.population));
  result->set_generations(static_cast<uint32_t>(options.ga.generations));
  result->set_refinement(options.refine ? "nelder_mead" : "none");
  result->set_lines_per_mode(static_cast<uint32_t>(lines));
  result->set_circle_radius(radius);
  result->set_sample_time_s(sample_time_s);
  result->set_loci_distance_before(d_before->value);
  result->set_loci_distance_before_hz(d_before->freq_hz);
  result->set_loci_distance_after(d_after->value);
  result->set_loci_distance_after_hz(d_after->freq_hz);
  result->set_loci_distance_conventional(d_conventional->value);
  result->set_loci_distance_conventional_hz(d_conventional->freq_hz);
  result->set_notch_order_directional(static_cast<uint32_t>(2 * modes));
  result->set_notch_order_conventional(static_cast<uint32_t>(2 * modes * r));
  for (int i = 0; i < modes; ++i) {
    Status s = FillNotch(sites[i].frequency_hz, tuned.zeta_num[i], tuned.zeta_den[i], freq,
                         sample_time_s, result->mutable_modes(i)->mutable_notch());
    if (!s.ok()) return s.WithFieldPrefix(Format("modes[%d].notch", i));
  }
  for (int j = 0; j < r; ++j) {
    for (int i = 0; i < modes; ++i) {
      v1::ConventionalNotch* notch = result->add_conventional_notches();
      notch->set_loop(static_cast<uint32_t>(j));
      notch->set_mode(static_cast<uint32_t>(i));
      Status s =
          FillNotch(sites[i].frequency_hz, conventional[j].zeta_num[i], conventional[j].zeta_den[i],
                    freq, sample_time_s, notch->mutable_notch());
      if (!s.ok()) return s;
    }
  }
  FillSummary(tuned.summary, result->mutable_tuning());
  result->mutable_tuning()->set_message(
      tuned.summary.message + Format(" (%d screening round(s), %d of %d grid points active)",
                                     tuned.rounds, tuned.active_points, grid));
  const bool feasible = d_after->value >= radius * (1.0 - 1e-9);
  result->set_feasible(feasible);
  if (!feasible) {
    explanation += Format(
        "With the directional notches the loci still come within %.4g of -1 at "
        "%.4g Hz (circle radius %.4g).",
        d_after->value, d_after->freq_hz, radius);
  }
  result->set_explanation(explanation);
  result->set_solve_time_s(Seconds(start));

  // The report.
  std::string text = Format("Directional notch filters (Hoogendijk et al. 2014), %s side\n",
                            result->side().c_str());
  text +=
      Format("  GA population %d x %d generations, seed %llu, refinement %s, %d line(s) per mode\n",
             options.ga.population, options.ga.generations,
             static_cast<unsigned long long>(options.ga.seed), result->refinement().c_str(), lines);
  text +=
      "  mode  f [Hz]     J          J axis     other cols [dB]  notch zeta_num  zeta_den  depth "
      "[dB]  angles [deg]\n";
  for (int i = 0; i < modes; ++i) {
    const auto& m = result->modes(i);
    std::string angles;
    for (double a : m.angles_deg()) angles += Format(" %.3f", a);
    text +=
        Format("  %4d  %-9.4g  %-9.3g  %-9.3g  %-15.1f  %-14.4g  %-8.4g  %-10.1f %s\n", i + 1,
               m.frequency_hz(), m.cost(), m.cost_axis_aligned(), m.other_columns_db(),
               m.notch().zeta_num(), m.notch().zeta_den(), m.notch().depth_db(), angles.c_str());
  }
  text += Format(
      "  loci min |1 + lambda|: before %.4g (%.4g Hz), directional %.4g (%.4g Hz), "
      "conventional %.4g (%.4g Hz); circle %.3g\n",
      d_before->value, d_before->freq_hz, d_after->value, d_after->freq_hz, d_conventional->value,
      d_conventional->freq_hz, radius);
  text += Format("  notch states: directional %d, one notch per loop per mode %d\n", 2 * modes,
                 2 * modes * r);
  text += "  tuning: " + tuned.summary.BriefReport() + "\n";
  text += Format("  %s%s\n", feasible ? "feasible" : "NOT feasible: ", explanation.c_str());
  result->set_report(text);
  context.Report(1.0, modes + 2, d_after->value, "done");
  return Status::Ok();
}

}  // namespace servotune::mode_shape
