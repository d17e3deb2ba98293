// Writes a MultirateFfResult: one MultirateFfDesign per approach, the multiplicity sets, the zeros,
// the best design, and the DesignOutcome (feasible, explanation, the printed report, the headline
// metrics of the best design against the single-rate one).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "approach.h"
#include "evaluation.h"
#include "model.h"
#include "servotune/v1/multirate_ff.pb.h"
#include "zeros.h"

namespace servotune::multirate_ff {

class ResultWriter {
 public:
  ResultWriter(const v1::MultirateFfRequest& request, const Model& model, const Model* true_model,
               int samples, int fine_steps, const std::vector<double>& gain_grid,
               v1::MultirateFfResult* result);

  void Zeros(const Eigen::VectorXcd& continuous, const DiscreteZeros* discrete);
  void Warn(std::string warning);
  // gain_*: outputs x frequencies (empty when not computed); candidate_rms: per candidate of
  // built.candidates, the design-model RMS per output (empty when not simulated).
  void AddDesign(const Approach& approach, const BuiltLaw& built, const Eigen::MatrixXd& u,
                 const Evaluation& design, const Evaluation* truth,
                 const Eigen::MatrixXd& gain_design, const Eigen::MatrixXd& gain_true,
                 const std::vector<std::vector<double>>& candidate_rms);
  // The best design, the report and the outcome.
  void Finish();

 private:
  std::string OutputName(int o) const;
  std::string OutputUnit(int o) const;
  void WriteReport(int best);
  void WriteMetrics(int best);

  const v1::MultirateFfRequest& request_;
  const Model& model_;
  const Model* true_model_;
  v1::MultirateFfResult* result_;
  std::string zero_text_;
};

}  // namespace servotune::multirate_ff
