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
    return InvalidArgument(name, "is singular (reciprocal condition number " +
                                     internal::DoubleText(rcond) + "), the RGA is undefined");
  // (1.9): Lambda = G o (G^-1)^T
  return Eigen::MatrixXcd(g.cwiseProduct(lu.inverse().transpose()));
}

StatusOr<frf::Frf> RelativeGainArray(const frf::Frf& plant) {
  if (Status s = internal::CheckSquare(plant, "plant"); !s.ok()) return s;
  frf::Frf rga = plant;
  rga.name = plant.name.empty() ? "rga" : "rga(" + plant.name + ")";
  for (int k = 0; k < plant.points(); ++k) {
    auto lambda = RelativeGainArray(plant.at(k), internal::PointField("plant", k));
    if (!lambda.ok())
      return Status(lambda.status().code(),
                    internal::AtHz(plant.freq_hz[k]) + lambda.status().message(),
                    lambda.status().field());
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
