#include "servotune/sdk/mimo/decoupling.h"

#include <cmath>

#include "mimo/check.h"

namespace servotune::mimo {

namespace {

// The turn theta that makes z e^{j theta} as nearly real as possible, for the stacked real and
// imaginary parts W = [Re z  Im z]: Re(z e^{j theta}) = W [cos theta; -sin theta] is longest along
// the first right singular vector of W. The sign is chosen so the largest entry of Re(z e^{j
// theta}) is positive.
template <typename Vector>
double AlignTurn(const Vector& z) {
  Eigen::MatrixXd w(z.size(), 2);
  w.col(0) = z.real();
  w.col(1) = z.imag();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(w, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector2d direction = svd.matrixV().col(0);
  double theta = std::atan2(-direction[1], direction[0]);
  const Eigen::VectorXd k = w * Eigen::Vector2d(std::cos(theta), -std::sin(theta));
  Eigen::Index largest = 0;
  if (k.size() > 0) k.cwiseAbs().maxCoeff(&largest);
  if (k.size() > 0 && k[largest] < 0.0) theta += theta > 0.0 ? -EIGEN_PI : EIGEN_PI;
  return theta;
}

}  // namespace

RealApproximation Align(const Eigen::MatrixXcd& z, AlignPhase phase) {
  const Eigen::Index cols = z.cols();
  RealApproximation a{Eigen::MatrixXd(z.rows(), cols), Eigen::VectorXd(cols),
                      Eigen::VectorXd(cols)};
  if (phase == AlignPhase::kCommon)
    a.theta_rad.setConstant(AlignTurn(z.reshaped()));
  else
    for (Eigen::Index i = 0; i < cols; ++i) a.theta_rad[i] = AlignTurn(z.col(i));
  for (Eigen::Index i = 0; i < cols; ++i) {
    const Eigen::VectorXcd turned = z.col(i) * std::polar(1.0, a.theta_rad[i]);
    a.matrix.col(i) = turned.real();
    a.column_residual[i] = turned.imag().norm();
  }
  return a;
}

StaticDecoupling StaticRealDecoupling(const Eigen::MatrixXcd& p, DecouplingMethod method) {
  StaticDecoupling d;
  d.real_approximation = Align(p, AlignPhase::kCommon).matrix;
  if (method == DecouplingMethod::kRealApproximationSvd) {
    // M 1.2.2: G0 = U S V^T, T_u = V, T_y = U^T
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(d.real_approximation,
                                          Eigen::ComputeThinU | Eigen::ComputeThinV);
    d.t_u = svd.matrixV();
    d.t_y = svd.matrixU().transpose();
    d.singular_values = svd.singularValues();
  } else {
    // B Prop. 6: T_y~ = U^H, T_u~ = V, made real by ALIGN.
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(p, Eigen::ComputeThinU | Eigen::ComputeThinV);
    d.t_u = Align(svd.matrixV()).matrix;
    d.t_y = Align(svd.matrixU()).matrix.transpose();
    d.singular_values = svd.singularValues();
  }
  d.decoupled = d.t_y.cast<std::complex<double>>() * p * d.t_u.cast<std::complex<double>>();
  return d;
}

StatusOr<StaticDecoupling> StaticRealDecoupling(const frf::Frf& plant, double f0_hz,
                                                DecouplingMethod method) {
  if (Status s = internal::CheckShape(plant, "plant"); !s.ok()) return s;
  if (Status s = internal::CheckGrid(plant.freq_hz, "plant.freq_hz"); !s.ok()) return s;
  const double low = plant.freq_hz[0];
  const double high = plant.freq_hz[plant.points() - 1];
  if (!(f0_hz >= low && f0_hz <= high))
    return InvalidArgument("f0_hz", Number(f0_hz) + " is outside the plant grid [" + Number(low) +
                                        ", " + Number(high) + "] Hz");
  Eigen::Index nearest = 0;
  (plant.freq_hz.log() - std::log(f0_hz)).abs().minCoeff(&nearest);
  StaticDecoupling d = StaticRealDecoupling(plant.at(static_cast<int>(nearest)), method);
  d.freq_hz = plant.freq_hz[nearest];
  d.index = static_cast<int>(nearest);
  return d;
}

StatusOr<frf::Frf> Decouple(const frf::Frf& plant, const Eigen::MatrixXd& t_y,
                            const Eigen::MatrixXd& t_u) {
  if (Status s = internal::CheckShape(plant, "plant"); !s.ok()) return s;
  if (t_y.cols() != plant.outputs || t_y.rows() == 0)
    return InvalidArgument("t_y", "is " + std::to_string(t_y.rows()) + " x " +
                                      std::to_string(t_y.cols()) + ", expected r x " +
                                      std::to_string(plant.outputs) + " (plant outputs)");
  if (t_u.rows() != plant.inputs || t_u.cols() == 0)
    return InvalidArgument("t_u", "is " + std::to_string(t_u.rows()) + " x " +
                                      std::to_string(t_u.cols()) + ", expected " +
                                      std::to_string(plant.inputs) + " (plant inputs) x r");
  frf::Frf out(plant.freq_hz, static_cast<int>(t_y.rows()), static_cast<int>(t_u.cols()));
  out.sample_time_s = plant.sample_time_s;
  out.name = plant.name.empty() ? "decoupled" : "decoupled(" + plant.name + ")";
  const Eigen::MatrixXcd ty = t_y.cast<std::complex<double>>();
  const Eigen::MatrixXcd tu = t_u.cast<std::complex<double>>();
  for (int k = 0; k < plant.points(); ++k) out.set(k, ty * plant.at(k) * tu);
  return out;
}

StatusOr<SvdDirections> SingularValueDirections(const frf::Frf& plant) {
  if (Status s = internal::CheckShape(plant, "plant"); !s.ok()) return s;
  const int r = std::min(plant.outputs, plant.inputs);
  SvdDirections d{plant.freq_hz, Eigen::ArrayXXd(plant.points(), r), {}, {}};
  d.u.reserve(plant.points());
  d.v.reserve(plant.points());
  for (int k = 0; k < plant.points(); ++k) {
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(plant.at(k), Eigen::ComputeThinU | Eigen::ComputeThinV);
    d.singular_values.row(k) = svd.singularValues().transpose();
    d.u.push_back(svd.matrixU());
    d.v.push_back(svd.matrixV());
  }
  return d;
}

}  // namespace servotune::mimo
