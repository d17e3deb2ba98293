// Solve time of the conic backends on random feasible problems
// (tests/data/conic/random_problems.h): native vs Ipopt vs CVXOPT conelp, measured in the same run,
// for n in {2, 33} x m in {1e3, 1e4, 2.3e5} cones, plus the 2 x 3000 case (issue 4: native under 1
// ms there, and at least 10x faster than both others at n = 33, m = 2.3e5).
//
// CVXOPT runs in a /usr/bin/python3 subprocess on the same problem written to a temporary file
// (tests/data/conic/make_problems.py --solve); its time is conelp's own, measured inside python, so
// neither the interpreter start nor the file transfer is counted. conelp runs at tolerance 1e-8
// (it breaks down at the native default 1e-9 on some of these problems), which if anything favours
// it. The table of ratios is printed at the end. Set SERVOTUNE_BENCH_SKIP_CVXOPT=1 to leave CVXOPT
// out (it takes minutes at m = 2.3e5).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "../data/conic/problem_file.h"
#include "../data/conic/random_problems.h"
#include "bench_main.h"
#include "servotune/sdk/conic/solver.h"

namespace servotune::conic {
namespace {

using Case = std::pair<int, int>;  // (variables, cones)

const Problem& ProblemFor(int n, int m) {
  static std::map<Case, std::unique_ptr<Problem>> cache;
  auto& slot = cache[{n, m}];
  if (!slot) {
    testing::RandomData random(1000u + static_cast<unsigned>(n) * 7u + static_cast<unsigned>(m));
    slot = std::make_unique<Problem>(
        testing::RandomFeasibleProblem(testing::RandomShape{n, m, 0, true, 0}, &random));
  }
  return *slot;
}

struct Measured {
  double seconds = 0.0;  // per solve
  double objective = 0.0;
  int iterations = 0;
  bool ok = false;
};
std::map<std::tuple<std::string, int, int>, Measured>& Table() {
  static std::map<std::tuple<std::string, int, int>, Measured> table;
  return table;
}

void SolveWith(benchmark::State& state, Backend backend, bool working_set = false) {
  const int n = static_cast<int>(state.range(0));
  const int m = static_cast<int>(state.range(1));
  const Problem& problem = ProblemFor(n, m);
  Options options;
  options.backend = backend;
  options.working_set = working_set;
  const std::string name = working_set ? "native_ws" : BackendName(backend);
  Solution solution;
  Summary summary;
  double total = 0.0;
  int solves = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    Solve(options, problem, &solution, &summary);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ++solves;
    if (summary.termination != Termination::kConverged) {
      state.SkipWithError((name + ": " + summary.message).c_str());
      break;
    }
  }
  state.counters["iterations"] = summary.iterations;
  state.counters["objective"] = summary.objective;
  if (working_set) state.counters["working_set"] = summary.working_set_cones;
  Table()[{name, n, m}] = {total / std::max(solves, 1), summary.objective, summary.iterations,
                           summary.termination == Termination::kConverged};
}

void BM_Native(benchmark::State& state) { SolveWith(state, Backend::kNative); }
// The same native IPM on a working set of the cones (Options::working_set).
void BM_NativeWorkingSet(benchmark::State& state) { SolveWith(state, Backend::kNative, true); }
void BM_Ipopt(benchmark::State& state) { SolveWith(state, Backend::kIpopt); }

// conelp on the same problem, in a python subprocess; the reported time is conelp's own.
void BM_Cvxopt(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int m = static_cast<int>(state.range(1));
  if (std::getenv("SERVOTUNE_BENCH_SKIP_CVXOPT") != nullptr) {
    state.SkipWithError("skipped (SERVOTUNE_BENCH_SKIP_CVXOPT)");
    for (auto _ : state) {
    }
    return;
  }
  const std::string path = std::string(SERVOTUNE_BINARY_DIR) + "/conic_bench_problem_" +
                           std::to_string(n) + "_" + std::to_string(m) + "_" +
                           std::to_string(getpid()) + ".txt";
  if (!testing::WriteProblemFile(ProblemFor(n, m), path)) {
    state.SkipWithError(("cannot write " + path).c_str());
    for (auto _ : state) {
    }
    return;
  }
  const std::string command = "/usr/bin/python3 " + std::string(SERVOTUNE_SOURCE_DIR) +
                              "/tests/data/conic/make_problems.py --tolerance 1e-8 --solve " + path;
  Measured measured;
  for (auto _ : state) {
    std::FILE* pipe = popen(command.c_str(), "r");
    char line[512] = {0};
    const bool read = pipe != nullptr && std::fgets(line, sizeof(line), pipe) != nullptr;
    if (pipe != nullptr) pclose(pipe);
    char status[64] = {0};
    double objective = 0.0, seconds = 0.0;
    int iterations = 0;
    if (!read || std::sscanf(line,
                             "{\"status\": \"%63[^\"]\", \"objective\": %lf, \"iterations\": %d, "
                             "\"solve_time_s\": %lf}",
                             status, &objective, &iterations, &seconds) != 4) {
      state.SkipWithError(("cvxopt: unexpected output: " + std::string(line)).c_str());
      break;
    }
    state.SetIterationTime(seconds);
    measured = {seconds, objective, iterations, std::string(status) == "optimal"};
    state.counters["iterations"] = iterations;
    state.counters["objective"] = objective;
    state.counters["cvxopt_solve_s"] = seconds;
  }
  std::remove(path.c_str());
  Table()[{"cvxopt", n, m}] = measured;
}

void Cases(benchmark::internal::Benchmark* b) {
  for (int n : {2, 33}) {
    for (int m : {1000, 10000, 230000}) b->Args({n, m});
  }
  b->Args({2, 3000});
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_Native)->Apply(Cases);
BENCHMARK(BM_NativeWorkingSet)->Apply(Cases);
BENCHMARK(BM_Ipopt)->Apply(Cases)->Iterations(1);
BENCHMARK(BM_Cvxopt)->Apply(Cases)->Iterations(1)->UseManualTime();

void PrintRatios() {
  std::printf("\n%6s %8s %12s %12s %12s %12s %10s %10s %10s  %s\n", "n", "cones", "native[ms]",
              "nat+ws[ms]", "ipopt[ms]", "cvxopt[ms]", "nat/nat+ws", "ipopt/nat", "cvx/nat",
              "objectives (native, native+ws, ipopt, cvxopt)");
  for (const auto& [key, native] : Table()) {
    const auto& [backend, n, m] = key;
    if (backend != "native") continue;
    const auto find = [&](const char* name) -> const Measured* {
      const auto it = Table().find({name, n, m});
      return it != Table().end() && it->second.ok ? &it->second : nullptr;
    };
    const Measured* ipopt = find("ipopt");
    const Measured* cvxopt = find("cvxopt");
    const Measured* with_set = find("native_ws");
    const auto ms = [](const Measured* r) { return r ? r->seconds * 1e3 : NAN; };
    const auto ratio = [&](const Measured* r) { return r ? r->seconds / native.seconds : NAN; };
    std::printf(
        "%6d %8d %12.3f %12.3f %12.3f %12.3f %10.1f %10.1f %10.1f  %.9g, %.9g, %.9g, %.9g\n", n, m,
        native.seconds * 1e3, ms(with_set), ms(ipopt), ms(cvxopt),
        with_set ? native.seconds / with_set->seconds : NAN, ratio(ipopt), ratio(cvxopt),
        native.objective, with_set ? with_set->objective : NAN, ipopt ? ipopt->objective : NAN,
        cvxopt ? cvxopt->objective : NAN);
  }
}

}  // namespace
}  // namespace servotune::conic

int main(int argc, char** argv) {
  if (int code = servotune::bench::RunBenchmarks(argc, argv); code != 0) return code;
  servotune::conic::PrintRatios();
  return 0;
}
