#include "servotune/sdk/lti/multirate.h"

#include <algorithm>
#include <string>

#include "lti/check.h"

namespace servotune::lti {

Eigen::MatrixXd MultirateSystem::Expansion() const {
  const int m = static_cast<int>(multiplicities.size());
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(frame_samples * m, b.cols());
  for (int p = 0; p < frame_samples; ++p)
    for (int l = 0; l < m; ++l)
      if (hold(p, l) >= 0) e(p * m + l, hold(p, l)) = 1.0;
  return e;
}

StatusOr<MultirateSystem> MultirateInputMatrix(const StateSpace& continuous,
                                               double input_sample_time_s,
                                               const std::vector<int>& multiplicities) {
  if (Status s = continuous.Validate("model"); !s.ok()) return s;
  if (continuous.discrete())
    return InvalidArgument("model.sample_time_s", "the model must be continuous");
  if (Status s = internal::CheckSampleTime("sample_time_s", input_sample_time_s); !s.ok()) return s;
  const int n = continuous.states(), m = continuous.inputs();
  if (static_cast<int>(multiplicities.size()) != m)
    return InvalidArgument("multiplicities", std::to_string(multiplicities.size()) +
                                                 " values for " + std::to_string(m) + " inputs");
  std::string sum_text;
  int sum = 0;
  for (int l = 0; l < m; ++l) {
    if (multiplicities[l] < 0)
      return InvalidArgument("multiplicities[" + std::to_string(l) + "]",
                             std::to_string(multiplicities[l]) + " is negative");
    sum += multiplicities[l];
    sum_text += (l ? " + " : "") + std::to_string(multiplicities[l]);
  }
  if (sum != n)  // (3.12)
    return InvalidArgument("multiplicities", sum_text + " = " + std::to_string(sum) +
                                                 " does not add up to the model order " +
                                                 std::to_string(n));
  MultirateSystem mr;
  mr.multiplicities = multiplicities;
  mr.frame_samples = *std::max_element(multiplicities.begin(), multiplicities.end());  // (3.11)
  mr.input_sample_time_s = input_sample_time_s;
  const int frame = mr.frame_samples;
  for (int l = 0; l < m; ++l) {
    if (multiplicities[l] > 0 && frame % multiplicities[l] != 0)
      return InvalidArgument("multiplicities[" + std::to_string(l) + "]",
                             std::to_string(multiplicities[l]) +
                                 " does not divide N = " + std::to_string(frame) +
                                 ": T_ul = N / sigma_l T_u (3.13) is " + "not on the T_u grid");
  }
  StatusOr<StateSpace> frame_model = ZohDiscretize(continuous, mr.frame_time_s());
  if (!frame_model.ok()) return frame_model.status();
  mr.a = frame_model->A;  // (3.17)
  mr.b.resize(n, n);
  mr.hold = Eigen::MatrixXi::Constant(frame, m, -1);
  int column = 0;
  for (int l = 0; l < m; ++l) {
    const int sigma = multiplicities[l];
    if (sigma == 0) continue;
    const int hold_samples = frame / sigma;  // T_ul / T_u
    StateSpace single = continuous;
    single.B = continuous.B.col(l);
    single.D = Eigen::MatrixXd::Zero(continuous.outputs(), 1);
    auto held = ZohDiscretize(single, hold_samples * input_sample_time_s);  // (3.23)
    if (!held.ok()) return held.status();
    // (3.22): the j-th value (j = 0..sigma-1) acts through A_sl^(sigma - 1 - j) b_sl.
    Eigen::VectorXd column_vector = held->B.col(0);
    for (int j = sigma - 1; j >= 0; --j) {
      mr.b.col(column + j) = column_vector;
      column_vector = held->A * column_vector;
    }
    for (int j = 0; j < sigma; ++j)
      for (int p = j * hold_samples; p < (j + 1) * hold_samples; ++p) mr.hold(p, l) = column + j;
    column += sigma;
  }
  return mr;
}

double SmallestSingularValue(const Eigen::MatrixXd& b) {
  if (b.size() == 0) return 0.0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(b);
  return svd.singularValues()[svd.singularValues().size() - 1];
}

std::vector<std::vector<int>> MultiplicitySets(int order, int inputs) {
  std::vector<std::vector<int>> sets;
  if (inputs < 1 || order < 0) return sets;
  std::vector<int> current(inputs, 0);
  // Depth-first over the first m - 1 entries; the last takes what remains.
  auto fill = [&](auto&& self, int index, int remaining) -> void {
    if (index == inputs - 1) {
      current[index] = remaining;
      sets.push_back(current);
      return;
    }
    for (int v = 0; v <= remaining; ++v) {
      current[index] = v;
      self(self, index + 1, remaining - v);
    }
  };
  fill(fill, 0, order);
  return sets;
}

}  // namespace servotune::lti
