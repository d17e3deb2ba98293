// servotune.v1.RealMatrix (common.proto: rows, cols, data row-major) to and from Eigen.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/status.h"

namespace servotune::v1 {
class RealMatrix;
}

namespace servotune {

void ToProto(const Eigen::MatrixXd& m, v1::RealMatrix* proto);

// The matrix, checked: rows x cols as declared and as expected (a negative expectation accepts any
// count), data of rows * cols finite values. Errors name "<field>", "<field>.data" or
// "<field>.data[i]".
StatusOr<Eigen::MatrixXd> FromProto(const v1::RealMatrix& proto, const std::string& field,
                                    Eigen::Index expected_rows = -1,
                                    Eigen::Index expected_cols = -1);

}  // namespace servotune
