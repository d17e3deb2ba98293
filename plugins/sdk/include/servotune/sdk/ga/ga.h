// A small real-coded genetic algorithm (DESIGN.md §4), in the manner of ceres::Solve: Options in,
// Summary out. Minimises a cost over a box lower <= x <= upper:
//
//   generation 0: `population` points drawn uniformly in the box;
//   each next generation: the `elite_count` best carried over unchanged (elitism); the rest bred
//   from parents chosen by tournament (the best of `tournament_size` drawn at random), combined by
//   blend crossover BLX-alpha (each gene uniform in [min - alpha d, max + alpha d], d = |p1 - p2|)
//   with probability crossover_probability, and mutated gene by gene with probability
//   mutation_probability by a Gaussian step of sigma = mutation_sigma * (upper - lower);
//   children are clipped to the box.
//
// Deterministic for a seed: the random numbers come from a xoshiro256** generator of this file
// (not <random>'s distributions, whose output differs between standard libraries), so the same
// seed gives the same result on every platform. The cost is evaluated population * generations
// times (generation 0 included), in a fixed order, one point at a time, with no heap allocation
// inside the loop.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace servotune::ga {

// The cost of a point x (size n). Must be deterministic; may return +inf for a point to reject.
using CostFunction = std::function<double(const Eigen::VectorXd& x)>;

struct Options {
  int population = 100;                // individuals per generation, >= 2
  int generations = 20;                // including the initial random one, >= 1
  uint64_t seed = 1;                   // any value; equal seeds give equal results
  int tournament_size = 2;             // >= 1 (1 = random parent)
  double crossover_probability = 0.9;  // in [0, 1]
  double blend_alpha = 0.5;            // BLX-alpha, >= 0
  double mutation_probability = 0.1;   // per gene, in [0, 1]
  double mutation_sigma = 0.05;        // per gene, times (upper - lower), >= 0
  int elite_count = 2;                 // in [0, population)

  bool IsValid(std::string* error) const;
};

enum class Termination {
  kCompleted,       // every generation evaluated
  kInvalidProblem,  // options or bounds invalid: Summary::message says which
};
const char* TerminationName(Termination t);  // "completed", "invalid_problem"

struct Summary {
  Termination termination = Termination::kInvalidProblem;
  std::string message;
  Eigen::VectorXd x;  // the best point found
  double cost = 0.0;  // its cost
  uint64_t seed = 0;  // as in Options
  int population = 0;
  int generations = 0;  // evaluated
  int evaluations = 0;
  std::vector<double> best_cost_history;  // best cost after each generation
  std::vector<double> mean_cost_history;  // mean finite cost of each generation
  double solve_time_s = 0.0;

  bool IsSolutionUsable() const { return termination == Termination::kCompleted; }
  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // a table a person reads: one row per generation
};

// Minimises cost over [lower, upper] (n >= 1 each, lower <= upper, finite).
void Solve(const Options& options, const CostFunction& cost, const Eigen::VectorXd& lower,
           const Eigen::VectorXd& upper, Summary* summary);

// The generator (xoshiro256**, seeded by splitmix64), exposed for other seeded methods and tests.
class Random {
 public:
  explicit Random(uint64_t seed);
  uint64_t Next();
  double Uniform();                      // [0, 1), 53 random bits
  double Uniform(double lo, double hi);  // [lo, hi)
  int UniformInt(int n);                 // {0, ..., n-1}, n >= 1
  double Normal();                       // standard normal (Box-Muller, both values used)

 private:
  uint64_t s_[4];
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace servotune::ga
