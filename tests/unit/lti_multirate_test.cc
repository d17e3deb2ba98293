// The multirate input matrix (M 3.17-3.23), its input generation and the multiplicity sets.
#include <gtest/gtest.h>

#include "servotune/sdk/lti/multirate.h"

namespace servotune::lti {
namespace {

// The two-inertia bench of M (3.39) (Table 3.2).
StateSpace TwoInertia() {
  const double jl = 8.4e-4, jr = 8.2e-4, dl = 4e-3, dr = 4e-3, k = 95.5;
  StateSpace g;
  g.A = Eigen::MatrixXd::Zero(4, 4);
  g.A(0, 2) = g.A(1, 3) = 1.0;
  g.A(2, 0) = -k / jl;
  g.A(2, 1) = k / jl;
  g.A(2, 2) = -dl / jl;
  g.A(3, 0) = k / jr;
  g.A(3, 1) = -k / jr;
  g.A(3, 3) = -dr / jr;
  g.B = Eigen::MatrixXd::Zero(4, 2);
  g.B(2, 0) = 1 / jl;
  g.B(3, 1) = 1 / jr;
  g.C = Eigen::MatrixXd::Identity(2, 4);
  g.D = Eigen::MatrixXd::Zero(2, 2);
  return g;
}

TEST(MultirateInputMatrix, SisoIsTheLiftedZohModel) {
  StateSpace g = TwoInertia();
  g.B = g.B.col(1).eval();
  g.C = g.C.row(0).eval();
  g.D = Eigen::MatrixXd::Zero(1, 1);
  const double tu = 4e-4;
  auto mr = MultirateInputMatrix(g, tu, {4});
  ASSERT_TRUE(mr.ok()) << mr.status().ToString();
  auto lifted = Lift(*ZohDiscretize(g, tu), 4);
  ASSERT_TRUE(lifted.ok());
  EXPECT_LT((mr->b - lifted->B).norm() / lifted->B.norm(), 1e-13);
  EXPECT_LT((mr->a - lifted->A).norm(), 1e-13);
  EXPECT_EQ(mr->frame_samples, 4);
  EXPECT_EQ(mr->Expansion(), Eigen::MatrixXd::Identity(4, 4));
}

// Input 0 held over 3 T_u once, input 1 changing every T_u three times: x(T_f) = A x(0) + B u.
TEST(MultirateInputMatrix, HoldsEachInputForItsOwnPeriod) {
  const StateSpace g = TwoInertia();
  const double tu = 4e-4;
  auto mr = MultirateInputMatrix(g, tu, {1, 3});
  ASSERT_TRUE(mr.ok()) << mr.status().ToString();
  EXPECT_EQ(mr->frame_samples, 3);
  const Eigen::VectorXd u = (Eigen::VectorXd(4) << 0.3, -0.2, 0.5, 0.1).finished();
  // Simulate sample by sample with u_0 = 0.3 held and u_1 = -0.2, 0.5, 0.1.
  auto d = ZohDiscretize(g, tu);
  Eigen::VectorXd x = (Eigen::VectorXd(4) << 1e-4, -2e-4, 0.01, 0.02).finished();
  const Eigen::VectorXd x0 = x;
  const Eigen::MatrixXd e = mr->Expansion();
  for (int p = 0; p < 3; ++p) x = d->A * x + d->B * (e.middleRows(2 * p, 2) * u);
  EXPECT_LT((x - (mr->a * x0 + mr->b * u)).norm() / x.norm(), 1e-12);
  EXPECT_EQ(mr->hold(0, 0), 0);
  EXPECT_EQ(mr->hold(2, 0), 0);
  EXPECT_EQ(mr->hold(2, 1), 3);
}

TEST(MultirateInputMatrix, NamesMultiplicitiesThatDoNotAddUp) {
  auto mr = MultirateInputMatrix(TwoInertia(), 4e-4, {1, 2});
  ASSERT_FALSE(mr.ok());
  EXPECT_EQ(mr.status().field(), "multiplicities");
  EXPECT_NE(mr.status().message().find("1 + 2 = 3 does not add up to the model order 4"),
            std::string::npos);
  auto odd = MultirateInputMatrix(TwoInertia(), 4e-4, {1, 1});
  ASSERT_FALSE(odd.ok());
}

TEST(MultiplicitySets, AreTheCompositionsOfTheOrder) {
  EXPECT_EQ(MultiplicitySets(4, 2),
            (std::vector<std::vector<int>>{{0, 4}, {1, 3}, {2, 2}, {3, 1}, {4, 0}}));
  EXPECT_EQ(MultiplicitySets(6, 3).size(), 28u);
  EXPECT_EQ(MultiplicitySets(3, 1), (std::vector<std::vector<int>>{{3}}));
}

}  // namespace
}  // namespace servotune::lti
