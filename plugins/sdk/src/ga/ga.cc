// The real-coded genetic algorithm of ga.h.
#include "servotune/sdk/ga/ga.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/report_text.h"

namespace servotune::ga {

using internal::Format;

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kCompleted:
      return "completed";
    case Termination::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

bool Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (population < 2) return fail(Format("population: %d is less than 2", population));
  if (generations < 1) return fail(Format("generations: %d is less than 1", generations));
  if (tournament_size < 1)
    return fail(Format("tournament_size: %d is less than 1", tournament_size));
  if (!(crossover_probability >= 0.0 && crossover_probability <= 1.0)) {
    return fail(Format("crossover_probability: %g is not in [0, 1]", crossover_probability));
  }
  if (!(blend_alpha >= 0.0 && std::isfinite(blend_alpha))) {
    return fail(Format("blend_alpha: %g is not a finite value >= 0", blend_alpha));
  }
  if (!(mutation_probability >= 0.0 && mutation_probability <= 1.0)) {
    return fail(Format("mutation_probability: %g is not in [0, 1]", mutation_probability));
  }
  if (!(mutation_sigma >= 0.0 && std::isfinite(mutation_sigma))) {
    return fail(Format("mutation_sigma: %g is not a finite value >= 0", mutation_sigma));
  }
  if (elite_count < 0 || elite_count >= population) {
    return fail(Format("elite_count: %d is not in [0, population = %d)", elite_count, population));
  }
  return true;
}

// ---- Random ---------------------------------------------------------------------------------

namespace {
uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

Random::Random(uint64_t seed) {
  uint64_t state = seed;
  for (uint64_t& s : s_) s = SplitMix64(&state);
}

uint64_t Random::Next() {
  const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Random::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

double Random::Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

int Random::UniformInt(int n) {
  // Multiply-shift: the high word of a 64x32 product is uniform enough for n << 2^32.
  return static_cast<int>((Next() >> 32) * static_cast<uint64_t>(n) >> 32);
}

double Random::Normal() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  double u1 = Uniform();
  while (u1 <= 0.0) u1 = Uniform();
  const double u2 = Uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * EIGEN_PI * u2);
  have_spare_ = true;
  return r * std::cos(2.0 * EIGEN_PI * u2);
}

// ---- Solve ----------------------------------------------------------------------------------

namespace {

// Costs that are NaN rank as +inf, so a bad point never wins a tournament.
double Sanitised(double c) { return std::isnan(c) ? std::numeric_limits<double>::infinity() : c; }

}  // namespace

void Solve(const Options& options, const CostFunction& cost, const Eigen::VectorXd& lower,
           const Eigen::VectorXd& upper, Summary* summary) {
  const auto start = internal::Clock::now();
  *summary = Summary{};
  summary->seed = options.seed;
  summary->population = options.population;
  std::string error;
  if (!options.IsValid(&error)) {
    summary->message = "options." + error;
    return;
  }
  const int n = static_cast<int>(lower.size());
  if (n < 1 || upper.size() != n) {
    summary->message = Format("bounds: lower has %d entries and upper %d (need equal, >= 1)", n,
                              static_cast<int>(upper.size()));
    return;
  }
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(lower(j)) || !std::isfinite(upper(j)) || lower(j) > upper(j)) {
      summary->message = Format("bounds[%d]: [%g, %g] is not a finite interval with lower <= upper",
                                j, lower(j), upper(j));
      return;
    }
  }
  if (!cost) {
    summary->message = "cost: no cost function";
    return;
  }

  const int size = options.population;
  const Eigen::VectorXd range = upper - lower;
  Random random(options.seed);
  std::vector<Eigen::VectorXd> current(size, Eigen::VectorXd(n)), next(size, Eigen::VectorXd(n));
  std::vector<double> current_cost(size), next_cost(size);
  std::vector<int> order(size);

  auto clip = [&](Eigen::VectorXd* x) { *x = x->cwiseMax(lower).cwiseMin(upper); };
  auto evaluate_all = [&](const std::vector<Eigen::VectorXd>& xs, std::vector<double>* costs,
                          int from) {
    for (int p = from; p < size; ++p) (*costs)[p] = Sanitised(cost(xs[p]));
    summary->evaluations += size - from;
  };
  auto record = [&](const std::vector<double>& costs) {
    std::iota(order.begin(), order.end(), 0);
    // Stable sort: ties keep the population order, so the ranking is deterministic.
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return costs[a] < costs[b]; });
    double sum = 0.0;
    int finite = 0;
    for (double c : costs) {
      if (std::isfinite(c)) {
        sum += c;
        ++finite;
      }
    }
    summary->best_cost_history.push_back(costs[order[0]]);
    summary->mean_cost_history.push_back(finite > 0 ? sum / finite
                                                    : std::numeric_limits<double>::infinity());
    ++summary->generations;
  };
  auto tournament = [&]() {
    int best = random.UniformInt(size);
    for (int t = 1; t < options.tournament_size; ++t) {
      const int challenger = random.UniformInt(size);
      if (current_cost[challenger] < current_cost[best]) best = challenger;
    }
    return best;
  };

  // Generation 0: uniform in the box.
  for (auto& x : current) {
    for (int j = 0; j < n; ++j) x(j) = random.Uniform(lower(j), upper(j));
  }
  evaluate_all(current, &current_cost, 0);
  record(current_cost);

  for (int g = 1; g < options.generations; ++g) {
    // Elitism: the best carried over unchanged (and not re-evaluated).
    for (int e = 0; e < options.elite_count; ++e) {
      next[e] = current[order[e]];
      next_cost[e] = current_cost[order[e]];
    }
    for (int p = options.elite_count; p < size; ++p) {
      const Eigen::VectorXd& a = current[tournament()];
      const Eigen::VectorXd& b = current[tournament()];
      Eigen::VectorXd& child = next[p];
      if (random.Uniform() < options.crossover_probability) {
        for (int j = 0; j < n; ++j) {  // BLX-alpha
          const double lo = std::min(a(j), b(j)), hi = std::max(a(j), b(j));
          const double d = options.blend_alpha * (hi - lo);
          child(j) = random.Uniform(lo - d, hi + d);
        }
      } else {
        child = a;
      }
      for (int j = 0; j < n; ++j) {
        if (random.Uniform() < options.mutation_probability) {
          child(j) += options.mutation_sigma * range(j) * random.Normal();
        }
      }
      clip(&child);
    }
    evaluate_all(next, &next_cost, options.elite_count);
    std::swap(current, next);
    std::swap(current_cost, next_cost);
    record(current_cost);
  }

  summary->x = current[order[0]];
  summary->cost = current_cost[order[0]];
  summary->termination = Termination::kCompleted;
  summary->message = Format("%d generations of %d evaluated", summary->generations, size);
  summary->solve_time_s = internal::Seconds(start);
}

std::string Summary::BriefReport() const {
  return Format(
      "ga: %s, best cost %.6g after %d generations x %d (%d evaluations, seed %llu), %.3g s",
      TerminationName(termination), cost, generations, population, evaluations,
      static_cast<unsigned long long>(seed), solve_time_s);
}

std::string Summary::FullReport() const {
  std::string text =
      "Genetic algorithm (tournament, BLX-alpha crossover, Gaussian mutation, "
      "elitism)\n";
  text += Format("  termination   %s: %s\n", TerminationName(termination), message.c_str());
  text += Format("  seed          %llu\n", static_cast<unsigned long long>(seed));
  text += Format("  population    %d\n  generations   %d\n  evaluations   %d\n", population,
                 generations, evaluations);
  text += Format("  best cost     %.9g\n  time          %.3g s\n", cost, solve_time_s);
  text += "  generation    best cost        mean cost\n";
  for (size_t g = 0; g < best_cost_history.size(); ++g) {
    text += Format("  %10zu    %-15.9g  %-15.9g\n", g, best_cost_history[g], mean_cost_history[g]);
  }
  return text;
}

}  // namespace servotune::ga
