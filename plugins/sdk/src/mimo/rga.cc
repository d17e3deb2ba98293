#include "servotune/sdk/mimo/rga.h"

#include "mimo/check.h"

namespace servotune::mimo {

namespace {

// Below this reciprocal condition number the inverse in (1.9) is noise.
constexpr double kSingularRcond = 1e-14;

}  // namespace

StatusOr<Eigen::MatrixXcd> RelativeGainArray(const Eigen::MatrixXcd& g, const std::string& name) {
  if (g.rows() != g.cols() || g.rows() == 0)
    return InvalidArgument(name, "is " + std::to_string(g.rows()) + " x " +
                                     std::to_string(g.cols()) +
                                     ", the RGA needs a non-empty square matrix");
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(g);
  const double rcond = lu.rcond();
  if (!(rcond > kSingularRcond))
    return InvalidArgument(name, "is singular (reciprocal condition number " + Number(rcond) +
                                     "), the RGA is undefined");
  // (1.9): Lambda = G o (G^-1)^T
  return Eigen::MatrixXcd(g.cwiseProduct(lu.inverse().transpose()));
}

StatusOr<frf::Frf> RelativeGainArray(const frf::Frf& plant) {
  if (Status s = internal::CheckSquare(plant, "plant"); !s.ok()) return s;
  const int n = plant.outputs;
  frf::Frf rga = plant;
  rga.name = plant.name.empty() ? "rga" : "rga(" + plant.name + ")";
  rga.coherence.resize(0, 0);
  if (n == 2) {
    // lambda_11 = p11 p22 / det = 1 / (1 - p12 p21 / (p11 p22)), lambda_12 = 1 - lambda_11, over
    // the whole grid; a (near-)singular point falls through to the LU path for its message.
    const auto p11 = plant.entry(0, 0), p12 = plant.entry(0, 1);
    const auto p21 = plant.entry(1, 0), p22 = plant.entry(1, 1);
    const Eigen::ArrayXcd diagonal = p11 * p22;
    const Eigen::ArrayXcd det = diagonal - p12 * p21;
    const Eigen::ArrayXd scale = diagonal.abs() + (p12 * p21).abs();
    if ((det.abs() > kSingularRcond * scale).all()) {
      rga.entry(0, 0) = diagonal / det;
      rga.entry(1, 1) = rga.entry(0, 0);
      rga.entry(0, 1) = 1.0 - rga.entry(0, 0);
      rga.entry(1, 0) = rga.entry(0, 1);
      return rga;
    }
  }
  for (int k = 0; k < plant.points(); ++k) {
    auto lambda = RelativeGainArray(plant.at(k), "plant");
    if (!lambda.ok())
      return StatusAt(lambda.status().code(), internal::PointField("plant", k),
                      internal::AtHz(plant.freq_hz[k]) + lambda.status().message());
    rga.set(k, *lambda);
  }
  return rga;
}

double RgaNumber(const Eigen::MatrixXcd& rga) {
  return (rga - Eigen::MatrixXcd::Identity(rga.rows(), rga.cols())).cwiseAbs().sum();
}

Eigen::ArrayXd RgaNumber(const frf::Frf& rga) {
  Eigen::ArrayXd number(rga.points());
  for (int k = 0; k < rga.points(); ++k) number[k] = RgaNumber(rga.at(k));
  return number;
}

}  // namespace servotune::mimo
