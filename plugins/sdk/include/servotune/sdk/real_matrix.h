// servotune.v1.RealMatrix (row-major, common.proto) to and from Eigen, and ComplexMatrix from it:
// the one conversion the plugins and clients share (results write their matrices, requests carry
// models as matrices).
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/status.h"
#include "servotune/v1/common.pb.h"

namespace servotune {

void WriteRealMatrix(const Eigen::MatrixXd& m, v1::RealMatrix* out);
// The complex one (ComplexMatrix: rows, cols, re and im row-major), e.g. an RGA.
void WriteComplexMatrix(const Eigen::MatrixXcd& m, v1::ComplexMatrix* out);

// The matrix as it is stored (rows x cols); data must have rows * cols finite values. Errors name
// `field` ("field.data" for the count, "field.data[i]" for a value).
StatusOr<Eigen::MatrixXd> ReadRealMatrix(const v1::RealMatrix& m, const std::string& field);

}  // namespace servotune
