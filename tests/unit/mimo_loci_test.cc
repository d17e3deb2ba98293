// Characteristic loci: tracking through crossings, known eigen-decompositions, distances, and the
// generalized Nyquist count against loops whose closed-loop poles are known (Routh / direct).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <vector>

#include "servotune/sdk/mimo/loci.h"

namespace servotune::mimo {
namespace {

using C = std::complex<double>;
constexpr double kPi = std::numbers::pi;

Eigen::ArrayXd LogGrid(double f_lo, double f_hi, int points) {
  return Eigen::ArrayXd::LinSpaced(points, std::log10(f_lo), std::log10(f_hi))
      .unaryExpr([](double e) { return std::pow(10.0, e); });
}

// diag(l_0(f), ..., l_{n-1}(f)) on the grid.
frf::Frf DiagonalLoop(const Eigen::ArrayXd& f, const std::vector<std::function<C(double)>>& l) {
  const int n = static_cast<int>(l.size());
  frf::Frf loop(f, n, n);
  for (int i = 0; i < n; ++i)
    for (Eigen::Index k = 0; k < f.size(); ++k) loop.entry(i, i)[k] = l[i](f[k]);
  return loop;
}

// The permutation pi with loci column j == l_{pi(j)} at k = 0, then checked at every k.
void ExpectLociFollow(const CharacteristicLoci& loci, const std::vector<Eigen::ArrayXcd>& expected,
                      double tolerance) {
  const int n = static_cast<int>(expected.size());
  ASSERT_EQ(loci.eigenvalues.cols(), n);
  for (int j = 0; j < n; ++j) {
    int match = -1;
    for (int i = 0; i < n; ++i)
      if (std::abs(loci.eigenvalues(0, j) - expected[i][0]) < tolerance) match = i;
    ASSERT_GE(match, 0) << "locus " << j << " at k = 0 matches no expected locus";
    for (Eigen::Index k = 0; k < loci.eigenvalues.rows(); ++k)
      ASSERT_LT(std::abs(loci.eigenvalues(k, j) - expected[match][k]), tolerance)
          << "locus " << j << " left l_" << match << " at k = " << k << " (" << loci.freq_hz[k]
          << " Hz)";
  }
}

TEST(MimoLoci, DiagonalLoopLociAreTheSisoLociThroughACrossing) {
  // l_0 = -j f0 / f and l_1 = -j f / f0 run along the negative imaginary axis in opposite
  // directions and meet at f0 = 7.3 Hz, between grid points: nearest-neighbour matching alone
  // would swap them there.
  const double f0 = 7.3;
  const Eigen::ArrayXd f = LogGrid(1.0, 50.0, 97);
  std::vector<std::function<C(double)>> l = {[&](double fh) { return C(0.0, -f0 / fh); },
                                             [&](double fh) { return C(0.0, -fh / f0); }};
  auto loci = TrackCharacteristicLoci(DiagonalLoop(f, l));
  ASSERT_TRUE(loci.ok()) << loci.status().ToString();
  std::vector<Eigen::ArrayXcd> expected(2, Eigen::ArrayXcd(f.size()));
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    expected[0][k] = l[0](f[k]);
    expected[1][k] = l[1](f[k]);
  }
  ExpectLociFollow(*loci, expected, 1e-12);
}

TEST(MimoLoci, ThreeLociCrossingAtAPointKeepTheirIdentity) {
  // Three straight loci in log f through one point z0 at f0 with directions 40 deg apart.
  const double f0 = 12.0;
  const C z0(-0.4, -0.8);
  const Eigen::ArrayXd f = LogGrid(2.0, 60.0, 80);
  std::vector<std::function<C(double)>> l;
  for (int i = 0; i < 3; ++i)
    l.push_back(
        [=](double fh) { return z0 + std::log(fh / f0) * std::polar(0.5 + 0.2 * i, 0.7 * i); });
  auto loci = TrackCharacteristicLoci(DiagonalLoop(f, l));
  ASSERT_TRUE(loci.ok());
  std::vector<Eigen::ArrayXcd> expected(3, Eigen::ArrayXcd(f.size()));
  for (int i = 0; i < 3; ++i)
    for (Eigen::Index k = 0; k < f.size(); ++k) expected[i][k] = l[i](f[k]);
  ExpectLociFollow(*loci, expected, 1e-10);
}

TEST(MimoLoci, KnownEigenDecomposition) {
  // L = V diag(l1, l2) V^-1 with a fixed, non-orthogonal complex V: the loci are l1 and l2.
  const Eigen::ArrayXd f = LogGrid(0.5, 200.0, 400);
  Eigen::Matrix2cd v;
  v << 1.0, C(0.3, 0.4), C(-0.5, 0.1), 2.0;
  const Eigen::Matrix2cd v_inv = v.inverse();
  auto l1 = [](double fh) {
    const C s(0.0, 2.0 * kPi * fh);
    return 400.0 / (s * (s + 30.0));
  };
  auto l2 = [](double fh) {
    const C s(0.0, 2.0 * kPi * fh);
    return 2000.0 * (s + 20.0) / (s * s * (s + 200.0));
  };
  frf::Frf loop(f, 2, 2);
  std::vector<Eigen::ArrayXcd> expected(2, Eigen::ArrayXcd(f.size()));
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    expected[0][k] = l1(f[k]);
    expected[1][k] = l2(f[k]);
    const Eigen::Matrix2cd lk =
        v * Eigen::Vector2cd(expected[0][k], expected[1][k]).asDiagonal() * v_inv;
    loop.set(static_cast<int>(k), lk);
  }
  auto loci = TrackCharacteristicLoci(loop);
  ASSERT_TRUE(loci.ok());
  ExpectLociFollow(*loci, expected, 1e-9 * 1e4);  // |l| reaches ~1e4 at the low end

  // Distance to -1 and to the 0.5 circle, against a direct scan of the two SISO loci.
  double best = 1e300;
  int best_k = -1;
  for (Eigen::Index k = 0; k < f.size(); ++k)
    for (int i = 0; i < 2; ++i)
      if (std::abs(1.0 + expected[i][k]) < best) {
        best = std::abs(1.0 + expected[i][k]);
        best_k = static_cast<int>(k);
      }
  const GridMinimum d = LociDistanceToPoint(*loci);
  EXPECT_NEAR(d.value, best, 1e-12);
  EXPECT_EQ(d.index, best_k);
  EXPECT_EQ(d.freq_hz, f[best_k]);
  EXPECT_NEAR(LociDistanceToCircle(*loci, -1.0, 0.5).value, best - 0.5, 1e-12);
  auto untracked = MinimumLociDistance(loop, -1.0, 0.5);
  ASSERT_TRUE(untracked.ok());
  EXPECT_NEAR(untracked->value, best - 0.5, 1e-12);
  EXPECT_EQ(untracked->index, best_k);
}

TEST(MimoLoci, LargerLoopUsesTheGeneralEigensolver) {
  const Eigen::ArrayXd f = LogGrid(1.0, 10.0, 50);
  Eigen::MatrixXcd v(4, 4);
  v << 1, 0.2, 0.1, 0, 0.3, 1, 0, 0.2, 0, 0.1, 1, 0.4, 0.2, 0, 0.3, 1;
  const Eigen::MatrixXcd v_inv = v.inverse();
  frf::Frf loop(f, 4, 4);
  std::vector<Eigen::ArrayXcd> expected(4, Eigen::ArrayXcd(f.size()));
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    Eigen::VectorXcd d(4);
    for (int i = 0; i < 4; ++i) d[i] = expected[i][k] = C(i + 1.0, -(i + 1.0) * f[k]) / f[k];
    loop.set(static_cast<int>(k), v * d.asDiagonal() * v_inv);
  }
  auto loci = TrackCharacteristicLoci(loop);
  ASSERT_TRUE(loci.ok());
  ExpectLociFollow(*loci, expected, 1e-10);
}

// A SISO loop on a dense grid as a 1 x 1 FRF.
frf::Frf Siso(const std::function<C(C)>& l, double f_lo, double f_hi, int points) {
  const Eigen::ArrayXd f = LogGrid(f_lo, f_hi, points);
  frf::Frf loop(f, 1, 1);
  for (Eigen::Index k = 0; k < f.size(); ++k) loop.values(k, 0) = l(C(0.0, 2.0 * kPi * f[k]));
  return loop;
}

TEST(MimoNyquist, ThirdOrderLoopStableBelowAndUnstableAboveTheCriticalGain) {
  // L = k / (s (s + a) (s + b)): closed loop s^3 + (a+b) s^2 + a b s + k, Routh-stable iff
  // k < a b (a + b); above it two poles in the right half plane.
  const double a = 5.0, b = 40.0, critical = a * b * (a + b);
  for (double k : {0.5 * critical, 2.0 * critical}) {
    const frf::Frf loop =
        Siso([&](C s) { return k / (s * (s + a) * (s + b)); }, 0.001, 1000.0, 3000);
    auto r = NyquistStability(loop);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->poles_at_origin, 1);
    if (k < critical) {
      EXPECT_TRUE(r->stable);
      EXPECT_EQ(r->closed_loop_unstable_poles, 0);
      EXPECT_EQ(r->encirclements, 0);
    } else {
      EXPECT_FALSE(r->stable);
      EXPECT_EQ(r->closed_loop_unstable_poles, 2);
      EXPECT_EQ(r->encirclements, -2);  // two clockwise encirclements of -1
    }
  }
}

TEST(MimoNyquist, DoubleIntegratorWithLeadAndLag) {
  // L = k (s + z) / (s^2 (s + p)): closed loop s^3 + p s^2 + k s + k z, stable iff p > z.
  for (auto [z, p, unstable] : {std::tuple{1.0, 10.0, 0}, std::tuple{10.0, 1.0, 2}}) {
    const frf::Frf loop =
        Siso([&](C s) { return 5.0 * (s + z) / (s * s * (s + p)); }, 1e-4, 1e3, 4000);
    auto r = NyquistStability(loop);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->poles_at_origin, 2);
    EXPECT_EQ(r->closed_loop_unstable_poles, unstable) << "z = " << z << ", p = " << p;
  }
}

TEST(MimoNyquist, OpenLoopUnstablePlant) {
  // L = k / (s - 1): closed-loop pole 1 - k, stable iff k > 1; L has one unstable pole.
  for (auto [k, unstable] : {std::pair{3.0, 0}, std::pair{0.5, 1}}) {
    const frf::Frf loop = Siso([&](C s) { return k / (s - 1.0); }, 1e-4, 1e3, 2000);
    NyquistOptions options;
    options.open_loop_unstable_poles = 1;
    auto r = NyquistStability(loop, options);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->poles_at_origin, 0);
    EXPECT_EQ(r->closed_loop_unstable_poles, unstable) << "k = " << k;
    EXPECT_EQ(r->stable, unstable == 0);
  }
}

TEST(MimoNyquist, CoupledTwoByTwoWithOneUnstableLocus) {
  // L = V diag(l1, l2) V^-1: stable l1 and l2 = 2 k_crit / (s (s + a) (s + b)), whose closed loop
  // has two right-half-plane poles; the MIMO closed loop has the union of the poles.
  const double a = 5.0, b = 40.0, critical = a * b * (a + b);
  const Eigen::ArrayXd f = LogGrid(0.001, 1000.0, 3000);
  Eigen::Matrix2cd v;
  v << 1.0, 0.4, -0.3, 1.0;
  const Eigen::Matrix2cd v_inv = v.inverse();
  frf::Frf loop(f, 2, 2), stable_loop(f, 2, 2);
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    const C s(0.0, 2.0 * kPi * f[k]);
    const C l1 = 50.0 / (s * (s + 20.0));
    const C l2_bad = 2.0 * critical / (s * (s + a) * (s + b));
    const C l2_good = 0.5 * critical / (s * (s + a) * (s + b));
    loop.set(static_cast<int>(k), v * Eigen::Vector2cd(l1, l2_bad).asDiagonal() * v_inv);
    stable_loop.set(static_cast<int>(k), v * Eigen::Vector2cd(l1, l2_good).asDiagonal() * v_inv);
  }
  auto r = NyquistStability(loop);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->poles_at_origin, 2);
  EXPECT_EQ(r->closed_loop_unstable_poles, 2);
  auto ok = NyquistStability(stable_loop);
  ASSERT_TRUE(ok.ok());
  EXPECT_TRUE(ok->stable);
}

TEST(MimoNyquist, SampledDataLoopUpToTheNyquistFrequency) {
  // L(z) = g / (z - 1), z = e^{j w T}: closed-loop pole z = 1 - g, stable iff 0 < g < 2. The grid
  // runs up to the Nyquist frequency 1 / (2 T) where L is real.
  const double t = 1e-3;
  const Eigen::ArrayXd f = LogGrid(0.01, 0.5 / t, 3000);
  for (auto [gain, unstable] : {std::pair{1.0, 0}, std::pair{1.9, 0}, std::pair{3.0, 1}}) {
    frf::Frf loop(f, 1, 1);
    loop.sample_time_s = t;
    for (Eigen::Index k = 0; k < f.size(); ++k)
      loop.values(k, 0) = gain / (std::polar(1.0, 2.0 * kPi * f[k] * t) - 1.0);
    auto r = NyquistStability(loop);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->poles_at_origin, 1);
    EXPECT_EQ(r->closed_loop_unstable_poles, unstable) << "gain " << gain;
  }
}

TEST(MimoLoci, RejectsBadInput) {
  Eigen::ArrayXd f(3);
  f << 1.0, 2.0, 3.0;
  EXPECT_EQ(TrackCharacteristicLoci(frf::Frf(f, 2, 3)).status().field(), "loop");
  frf::Frf loop(f, 2, 2);
  loop.values(1, 3) = C(std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_EQ(TrackCharacteristicLoci(loop).status().field(), "loop.values[1]");
  loop.values(1, 3) = 0.0;
  loop.freq_hz[2] = 2.0;
  EXPECT_EQ(NyquistStability(loop).status().field(), "loop.freq_hz[2]");
  NyquistOptions options;
  options.open_loop_unstable_poles = -1;
  loop.freq_hz[2] = 3.0;
  EXPECT_EQ(NyquistStability(loop, options).status().field(), "options.open_loop_unstable_poles");
  EXPECT_EQ(MinimumLociDistance(loop, -1.0, -0.5).status().field(), "radius");
}

}  // namespace
}  // namespace servotune::mimo
