#include "servotune/sdk/real_matrix.h"

#include <cmath>

#include "servotune/sdk/text.h"

namespace servotune {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void WriteRealMatrix(const Eigen::MatrixXd& m, v1::RealMatrix* out) {
  out->set_rows(static_cast<uint32_t>(m.rows()));
  out->set_cols(static_cast<uint32_t>(m.cols()));
  out->mutable_data()->Resize(static_cast<int>(m.size()), 0.0);
  Eigen::Map<RowMajor>(out->mutable_data()->mutable_data(), m.rows(), m.cols()) = m;
}

void WriteComplexMatrix(const Eigen::MatrixXcd& m, v1::ComplexMatrix* out) {
  out->set_rows(static_cast<uint32_t>(m.rows()));
  out->set_cols(static_cast<uint32_t>(m.cols()));
  out->clear_re();
  out->clear_im();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      out->add_re(m(r, c).real());
      out->add_im(m(r, c).imag());
    }
  }
}

StatusOr<Eigen::MatrixXd> ReadRealMatrix(const v1::RealMatrix& m, const std::string& field) {
  if (m.data_size() != static_cast<int64_t>(m.rows()) * m.cols())
    return InvalidArgument(field + ".data", std::to_string(m.data_size()) + " values for " +
                                                std::to_string(m.rows()) + " x " +
                                                std::to_string(m.cols()));
  for (int i = 0; i < m.data_size(); ++i)
    if (!std::isfinite(m.data(i)))
      return InvalidArgument(Indexed(field + ".data", i), Number(m.data(i)) + " is not finite");
  return Eigen::MatrixXd(Eigen::Map<const RowMajor>(m.data().data(), m.rows(), m.cols()));
}

}  // namespace servotune
