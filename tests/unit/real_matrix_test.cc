// RealMatrix (row-major) to and from Eigen.
#include "servotune/sdk/real_matrix.h"

#include <gtest/gtest.h>

#include <cmath>

namespace servotune {
namespace {

TEST(RealMatrix, RoundTripIsRowMajor) {
  const Eigen::MatrixXd m = (Eigen::MatrixXd(2, 3) << 1, 2, 3, 4, 5, 6).finished();
  v1::RealMatrix proto;
  WriteRealMatrix(m, &proto);
  ASSERT_EQ(proto.data_size(), 6);
  EXPECT_EQ(proto.data(1), 2.0);  // row 0, column 1
  EXPECT_EQ(proto.data(3), 4.0);  // row 1, column 0
  auto back = ReadRealMatrix(proto, "m");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, m);
}

TEST(RealMatrix, NamesTheFieldOfBadData) {
  v1::RealMatrix proto;
  proto.set_rows(2);
  proto.set_cols(2);
  proto.add_data(1.0);
  auto short_data = ReadRealMatrix(proto, "model.a");
  ASSERT_FALSE(short_data.ok());
  EXPECT_EQ(short_data.status().field(), "model.a.data");
  for (int i = 0; i < 3; ++i) proto.add_data(i == 1 ? NAN : 0.0);
  auto nan = ReadRealMatrix(proto, "model.a");
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.status().field(), "model.a.data[2]");
}

}  // namespace
}  // namespace servotune
