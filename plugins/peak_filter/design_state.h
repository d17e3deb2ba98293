// What the peak_filter method (peak_filter.cc) leaves for the result assembly (result.h): each
// axis' problem and design, and the MIMO loop with every filter in place.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "axis_design.h"
#include "request.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/grid_minimum.h"

namespace servotune::peak_filter {

struct AxisWork {
  int axis = 0;
  int peak_index = 0;
  double frequency_hz = 0.0;
  double crossover_hz = 0.0;
  AxisProblem problem;
  // (7.19)-(7.22) at the initial filter (rho_init, eta_init, alpha_min), and the largest alpha
  // the initial filter allows when it is robustly stable (else 0).
  std::vector<FamilyMargin> initial_checks;
  double alpha_initial_filter = 0.0;
  AxisDesign design;
  std::string explanation;  // non-empty: infeasible (or not designable)
  bool feasible() const { return explanation.empty() && design.feasible; }
};

// The MIMO loop with every designed filter: S_w = (I + P C F)^-1 and e_w = S_w S^-1 e (7.29).
struct WithFilters {
  std::vector<Eigen::ArrayXcd> filter;  // F_l on the grid per plant axis (1 without a design)
  frf::Frf sensitivity;                 // S_w
  frf::Frf predicted_error;             // e_w, n x 1
  mimo::GridMinimum loci_before;        // min |1 + lambda_i(P C)|
  mimo::GridMinimum loci_after;         // min |1 + lambda_i(P C F)|
};

}  // namespace servotune::peak_filter
