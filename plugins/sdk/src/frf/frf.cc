#include "servotune/sdk/frf.h"

namespace servotune::frf {

Frf::Frf(Eigen::ArrayXd freq, int outputs_, int inputs_)
    : freq_hz(std::move(freq)),
      outputs(outputs_),
      inputs(inputs_),
      values(Eigen::ArrayXXcd::Zero(freq_hz.size(), outputs_ * inputs_)) {}

Eigen::MatrixXcd Frf::at(int k) const {
  Eigen::MatrixXcd m(outputs, inputs);
  for (int o = 0; o < outputs; ++o)
    for (int i = 0; i < inputs; ++i) m(o, i) = values(k, column(o, i));
  return m;
}

void Frf::set(int k, const Eigen::MatrixXcd& m) {
  for (int o = 0; o < outputs; ++o)
    for (int i = 0; i < inputs; ++i) values(k, column(o, i)) = m(o, i);
}

}  // namespace servotune::frf
