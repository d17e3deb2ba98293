#include "servotune/sdk/real_matrix.h"

#include <cmath>

#include "frf/number_text.h"
#include "servotune/v1/common.pb.h"

namespace servotune {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

}  // namespace

void ToProto(const Eigen::MatrixXd& m, v1::RealMatrix* proto) {
  proto->set_rows(static_cast<uint32_t>(m.rows()));
  proto->set_cols(static_cast<uint32_t>(m.cols()));
  proto->mutable_data()->Resize(static_cast<int>(m.size()), 0.0);
  Eigen::Map<RowMajor>(proto->mutable_data()->mutable_data(), m.rows(), m.cols()) = m;
}

StatusOr<Eigen::MatrixXd> FromProto(const v1::RealMatrix& proto, const std::string& field,
                                    Eigen::Index expected_rows, Eigen::Index expected_cols) {
  const Eigen::Index rows = proto.rows(), cols = proto.cols();
  if ((expected_rows >= 0 && rows != expected_rows) ||
      (expected_cols >= 0 && cols != expected_cols))
    return InvalidArgument(field, Size(rows, cols) + " is not " +
                                      Size(expected_rows >= 0 ? expected_rows : rows,
                                           expected_cols >= 0 ? expected_cols : cols));
  if (proto.data_size() != rows * cols)
    return InvalidArgument(field + ".data",
                           std::to_string(proto.data_size()) + " values for " + Size(rows, cols));
  for (int i = 0; i < proto.data_size(); ++i)
    if (!std::isfinite(proto.data(i)))
      return InvalidArgument(field + ".data[" + std::to_string(i) + "]",
                             frf::internal::DoubleText(proto.data(i)) + " is not finite");
  return Eigen::MatrixXd(Eigen::Map<const RowMajor>(proto.data().data(), rows, cols));
}

}  // namespace servotune
