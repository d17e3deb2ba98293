#include "servotune/sdk/matrix_proto.h"

#include <cmath>
#include <string>

#include "servotune/sdk/text.h"

namespace servotune {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void MatrixToProto(const Eigen::MatrixXd& m, v1::RealMatrix* proto) {
  proto->set_rows(static_cast<uint32_t>(m.rows()));
  proto->set_cols(static_cast<uint32_t>(m.cols()));
  proto->mutable_data()->Resize(static_cast<int>(m.size()), 0.0);
  Eigen::Map<RowMajor>(proto->mutable_data()->mutable_data(), m.rows(), m.cols()) = m;
}

void MatrixToProto(const Eigen::MatrixXcd& m, v1::ComplexMatrix* proto) {
  proto->set_rows(static_cast<uint32_t>(m.rows()));
  proto->set_cols(static_cast<uint32_t>(m.cols()));
  proto->clear_re();
  proto->clear_im();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      proto->add_re(m(r, c).real());
      proto->add_im(m(r, c).imag());
    }
  }
}

StatusOr<Eigen::MatrixXd> MatrixFromProto(const v1::RealMatrix& proto, std::string_view field) {
  const std::string at(field);
  const int64_t expected = static_cast<int64_t>(proto.rows()) * proto.cols();
  if (proto.data_size() != expected) {
    return InvalidArgument(at + ".data", std::to_string(proto.data_size()) + " values for " +
                                             std::to_string(proto.rows()) + " x " +
                                             std::to_string(proto.cols()));
  }
  for (int i = 0; i < proto.data_size(); ++i) {
    if (!std::isfinite(proto.data(i))) {
      return InvalidArgument(Indexed(at + ".data", i), Number(proto.data(i)) + " is not finite");
    }
  }
  return Eigen::MatrixXd(
      Eigen::Map<const RowMajor>(proto.data().data(), proto.rows(), proto.cols()));
}

}  // namespace servotune
