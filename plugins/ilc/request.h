// Reading and validating an IlcRequest (ilc.h): the modes and options with their defaults
// (defaults.h), the reference, the weights, the update model, the limits, and the trial's error
// and feedforward. Errors name the field and the value.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "basis_update.h"
#include "differentiator.h"
#include "process_sensitivity.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/ilc.pb.h"

namespace servotune::ilc {

struct IlcInput {
  double sample_time_s = 0;
  int n = 0;                   // axes (outputs = inputs)
  int samples = 0;             // N
  std::string mode;            // "basis" | "lifted"
  std::string structure_name;  // "diagonal" | "full"
  Structure structure = Structure::kDiagonal;
  std::string differentiator_name;  // "multirate_zoh" | "backward"
  Differentiator differentiator = Differentiator::kMultirateZoh;
  std::vector<int> orders;                  // per basis
  std::vector<std::string> basis_names;     // per basis
  std::vector<ReferenceSamples> reference;  // per output, N x orders
  Weights weights;
  std::vector<ProcessSensitivity> model;  // per axis
  BasisUpdateOptions options;             // the actuator limits
  bool evaluate_only = false;             // no error given: u_ff = Psi theta_j, no update
  Eigen::MatrixXd error;                  // e_j, n x N (unless evaluate_only)
};

StatusOr<IlcInput> ReadRequest(const v1::IlcRequest& request);

// Lifted mode: f_j (n x N, zeros when absent) and the band tolerance.
StatusOr<Eigen::MatrixXd> ReadLiftedFeedforward(const v1::IlcRequest& request, const IlcInput& in);
StatusOr<double> ReadBandTolerance(const v1::IlcRequest& request);

// Basis mode: theta_j (zeros when absent) for `count` parameters.
StatusOr<Eigen::VectorXd> ReadTheta(const v1::IlcRequest& request, const IlcInput& in, int count);

}  // namespace servotune::ilc
