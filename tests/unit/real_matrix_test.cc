// RealMatrix (row-major) to and from Eigen.
#include "servotune/sdk/real_matrix.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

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

TEST(ComplexMatrix, IsWrittenRowMajorAsReAndIm) {
  Eigen::MatrixXcd m(2, 2);
  m << std::complex<double>(1, -1), 2, std::complex<double>(0, 3), 4;
  v1::ComplexMatrix proto;
  proto.add_re(99);  // replaced, not appended to
  WriteComplexMatrix(m, &proto);
  ASSERT_EQ(proto.re_size(), 4);
  ASSERT_EQ(proto.im_size(), 4);
  EXPECT_EQ(proto.rows(), 2u);
  EXPECT_EQ(proto.re(0), 1.0);
  EXPECT_EQ(proto.im(0), -1.0);
  EXPECT_EQ(proto.re(1), 2.0);  // row 0, column 1
  EXPECT_EQ(proto.im(2), 3.0);  // row 1, column 0
}

}  // namespace
}  // namespace servotune
