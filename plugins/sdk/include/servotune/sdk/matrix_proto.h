// Eigen matrices as the shared messages RealMatrix / ComplexMatrix (common.proto, row-major data).
#pragma once

#include <Eigen/Dense>
#include <string_view>

#include "servotune/sdk/status.h"
#include "servotune/v1/common.pb.h"

namespace servotune {

// m into *proto (rows, cols, data row-major), replacing what it held.
void MatrixToProto(const Eigen::MatrixXd& m, v1::RealMatrix* proto);
void MatrixToProto(const Eigen::MatrixXcd& m, v1::ComplexMatrix* proto);

// *proto as a matrix: data must hold rows x cols finite values (errors name `field` + ".data" or
// ".data[i]").
StatusOr<Eigen::MatrixXd> MatrixFromProto(const v1::RealMatrix& proto, std::string_view field);

}  // namespace servotune
