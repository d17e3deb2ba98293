// The text format of tests/data/conic/make_problems.py for conic::Problem (one linear block, one
// cone block), shared by tests/unit/conic_cvxopt_test.cc and tests/bench/conic_bench.cc.
#pragma once

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "servotune/sdk/conic/problem.h"

namespace servotune::conic::testing {

// CVXOPT conelp's answer stored with a problem.
struct CvxoptReference {
  std::string status;  // optimal | primal_infeasible | dual_infeasible
  double objective = 0.0;
  int iterations = 0;
};

struct ProblemFile {
  Problem problem{0};
  std::optional<CvxoptReference> reference;
};

// Reads a problem file; nullopt (and a message in *error) if it is malformed.
inline std::optional<ProblemFile> ReadProblemFile(const std::string& path, std::string* error) {
  std::ifstream in(path);
  std::string word;
  int version = 0, n = 0, ml = 0, mc = 0;
  if (!(in >> word >> version) || word != "servotune-conic-problem") {
    *error = path + ": not a servotune-conic-problem file";
    return std::nullopt;
  }
  if (!(in >> word >> n) || word != "n" || n < 1) {
    *error = path + ": bad 'n' line";
    return std::nullopt;
  }
  ProblemFile file{Problem(n), std::nullopt};
  Eigen::VectorXd c(n);
  in >> word;
  for (int i = 0; i < n; ++i) in >> c[i];
  in >> word >> ml;
  Eigen::MatrixXd G(ml, n);
  Eigen::VectorXd h(ml);
  for (int r = 0; r < ml; ++r) {
    for (int i = 0; i < n; ++i) in >> G(r, i);
    in >> h[r];
  }
  in >> word >> mc;
  Eigen::VectorXcd a(mc);
  Eigen::MatrixXcd A(mc, n);
  Eigen::VectorXd b(mc);
  Eigen::MatrixXd g(mc, n);
  Eigen::MatrixXd re(mc, n), im(mc, n);
  for (int j = 0; j < mc; ++j) {
    double ar = 0, ai = 0;
    in >> ar >> ai >> b[j];
    a[j] = {ar, ai};
    for (int i = 0; i < n; ++i) in >> re(j, i);
    for (int i = 0; i < n; ++i) in >> im(j, i);
    for (int i = 0; i < n; ++i) in >> g(j, i);
  }
  if (!in) {
    *error = path + ": truncated data";
    return std::nullopt;
  }
  A.real() = re;
  A.imag() = im;
  file.problem.SetObjective(c);
  if (ml > 0) file.problem.AddLinear("rows", G, h);
  if (mc > 0) file.problem.AddCones("cones", a, A, b, g);
  std::string tag;
  if (in >> tag && tag == "cvxopt") {
    CvxoptReference reference;
    std::string objective;
    in >> reference.status >> objective >> reference.iterations;
    reference.objective = std::stod(objective);  // accepts inf / -inf / nan
    file.reference = reference;
  }
  return file;
}

// Writes a problem in the same format (all linear blocks, then all cone blocks).
inline bool WriteProblemFile(const Problem& problem, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const int n = problem.num_variables();
  std::fprintf(f, "servotune-conic-problem 1\nn %d\nc", n);
  for (int i = 0; i < n; ++i) std::fprintf(f, " %.17g", problem.objective()[i]);
  std::fprintf(f, "\nlinear %d\n", problem.num_linear());
  for (const LinearBlock& block : problem.linear_blocks()) {
    for (int r = 0; r < block.size(); ++r) {
      for (int i = 0; i < n; ++i) std::fprintf(f, "%.17g ", block.G(r, i));
      std::fprintf(f, "%.17g\n", block.h[r]);
    }
  }
  std::fprintf(f, "cones %d\n", problem.num_cones());
  for (const ConeBlock& block : problem.cone_blocks()) {
    for (int j = 0; j < block.size(); ++j) {
      std::fprintf(f, "%.17g %.17g %.17g", block.a[j].real(), block.a[j].imag(), block.b[j]);
      for (int i = 0; i < n; ++i) std::fprintf(f, " %.17g", block.A(j, i).real());
      for (int i = 0; i < n; ++i) std::fprintf(f, " %.17g", block.A(j, i).imag());
      for (int i = 0; i < n; ++i) std::fprintf(f, " %.17g", block.g(j, i));
      std::fprintf(f, "\n");
    }
  }
  return std::fclose(f) == 0;
}

}  // namespace servotune::conic::testing
