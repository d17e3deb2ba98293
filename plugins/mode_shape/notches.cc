// The mode_shape plugin's notches (notches.h).
#include "notches.h"

#include <algorithm>
#include <cmath>

#include "servotune/sdk/lti/tustin.h"

namespace servotune::mode_shape {
namespace {

constexpr double kPi = EIGEN_PI;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kZetaMin = 1e-3;
constexpr double kZetaMax = 1.0;
constexpr double kDepthMaxNepers = 9.21;  // 80 dB

double NotchCost(const Eigen::VectorXd& x) {
  double c = 0.0;
  for (int i = 0; i < x.size() / 2; ++i) {
    c += 20.0 / std::log(10.0) * (x(2 * i + 1) + x(2 * i) - std::log(kZetaMin));
  }
  return c;
}

}  // namespace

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

double ReturnDistance::operator()(const Eigen::MatrixXcd& l) {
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

void DirectionalLoop::LoopAt(int k, const Complex* n, Eigen::MatrixXcd* ad, Eigen::VectorXcd* ad_d,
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

namespace {

// min_k distance(k) over some grid points for the notches of x (per notch (ln zeta_den,
// ln(zeta_den / zeta_num))), and where.
class NotchDistance {
 public:
  NotchDistance(const std::vector<NotchSite>& sites, const DistanceAt& distance_at)
      : sites_(sites), distance_at_(distance_at), values_(sites.size()) {}
  double operator()(const Eigen::VectorXd& x, const std::vector<int>& points, int* where) {
    double worst = kInf;
    for (int k : points) {
      for (size_t i = 0; i < sites_.size(); ++i) {
        const double zeta_den = std::exp(x(2 * i));
        values_[i] = sites_[i].At(k, zeta_den * std::exp(-x(2 * i + 1)), zeta_den);
      }
      const double d = distance_at_(k, values_.data());
      if (d < worst) {
        worst = d;
        if (where) *where = k;
      }
    }
    return worst;
  }

 private:
  const std::vector<NotchSite>& sites_;
  const DistanceAt& distance_at_;
  std::vector<Complex> values_;
};

// Starting points from gentle to strong, all m notches alike; the first feasible one on the active
// points, else the one that comes closest.
Eigen::VectorXd StartingPoint(int m, NotchDistance& min_distance, const std::vector<int>& active,
                              double radius) {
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
  return best_start;
}

// Nelder-Mead on the penalised cost over the active points, restarted once from its end point
// (Nelder-Mead on a kinked cost can stall at the boundary); *best_feasible: the cheapest point it
// met that met the circle on them (empty if none).
ga::NelderMeadSummary MinimisePenalised(const Eigen::VectorXd& x, const Eigen::VectorXd& lower,
                                        const Eigen::VectorXd& upper, NotchDistance& min_distance,
                                        const std::vector<int>& active, double radius,
                                        Eigen::VectorXd* best_feasible) {
  const double weight = 1e4;  // cost units (dB) per unit of distance inside the circle
  const int m = static_cast<int>(x.size() / 2);
  double best_feasible_cost = kInf;
  auto penalised = [&](const Eigen::VectorXd& y) {
    const double d = min_distance(y, active, nullptr);
    const double c = NotchCost(y);
    if (d >= radius && c < best_feasible_cost) {
      best_feasible_cost = c;
      *best_feasible = y;
    }
    return c + weight * std::max(0.0, radius - d);
  };
  ga::NelderMeadOptions options;
  options.initial_step = 0.3;
  options.x_tolerance = 1e-3;  // 0.1 % of a damping: far below what matters
  options.cost_tolerance = 1e-3;
  options.max_evaluations = 250 * m + 250;
  ga::NelderMeadSummary first, restart;
  ga::NelderMead(options, penalised, x, lower, upper, &first);
  ga::NelderMead(options, penalised, first.x, lower, upper, &restart);
  restart.evaluations += first.evaluations;
  restart.iterations += first.iterations;
  restart.initial_cost = first.initial_cost;
  return restart;
}

// The grid points outside `active` where the notches of x fail the circle, with their neighbours,
// added to `active` (kept sorted and unique).
void AddViolated(const Eigen::VectorXd& x, NotchDistance& min_distance, int grid_points,
                 double radius, std::vector<int>* active) {
  std::vector<int> added;
  for (int k = 0; k < grid_points; ++k) {
    if (std::binary_search(active->begin(), active->end(), k)) continue;
    if (min_distance(x, {k}, nullptr) < radius) {
      for (int j = std::max(0, k - 2); j <= std::min(grid_points - 1, k + 2); ++j)
        added.push_back(j);
    }
  }
  active->insert(active->end(), added.begin(), added.end());
  std::sort(active->begin(), active->end());
  active->erase(std::unique(active->begin(), active->end()), active->end());
}

}  // namespace

TunedNotches TuneNotches(const std::vector<NotchSite>& sites, const DistanceAt& distance_at,
                         std::vector<int> active, int grid_points, double radius) {
  TunedNotches tuned;
  const int m = static_cast<int>(sites.size());
  NotchDistance min_distance(sites, distance_at);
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
  Eigen::VectorXd x = StartingPoint(m, min_distance, active, radius);
  constexpr int kMaxRounds = 5;
  for (int round = 1; round <= kMaxRounds; ++round) {
    tuned.rounds = round;
    Eigen::VectorXd best_feasible;
    tuned.summary =
        MinimisePenalised(x, lower, upper, min_distance, active, radius, &best_feasible);
    x = best_feasible.size() > 0 ? best_feasible : tuned.summary.x;
    // Check on the whole grid; add what is violated (and its neighbours) to the active set.
    int where = -1;
    const double full = min_distance(x, all, &where);
    tuned.min_distance = full;
    tuned.min_distance_index = where;
    tuned.feasible = full >= radius * (1.0 - 1e-9);
    if (tuned.feasible || best_feasible.size() == 0) break;
    AddViolated(x, min_distance, grid_points, radius, &active);
  }
  tuned.active_points = static_cast<int>(active.size());
  for (int i = 0; i < m; ++i) {
    const double zeta_den = std::exp(x(2 * i));
    tuned.zeta_den.push_back(zeta_den);
    tuned.zeta_num.push_back(zeta_den * std::exp(-x(2 * i + 1)));
  }
  return tuned;
}

}  // namespace servotune::mode_shape
