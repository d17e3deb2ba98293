#include "closed_loop.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {
namespace {

// [A_p - t B_p D_c C_p, -t B_p C_c; B_c C_p, A_c]: u = -t C y, the controller always listening.
Eigen::MatrixXd LocusMatrix(const lti::StateSpace& p, const lti::StateSpace& c, double t) {
  const int np = p.states(), nc = c.states();
  Eigen::MatrixXd a(np + nc, np + nc);
  a.topLeftCorner(np, np) = p.A - t * p.B * c.D * p.C;
  a.topRightCorner(np, nc) = -t * p.B * c.C;
  a.bottomLeftCorner(nc, np) = c.B * p.C;
  a.bottomRightCorner(nc, nc) = c.A;
  return a;
}

Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& a) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(a, false).eigenvalues();
}

Status CheckPair(const lti::StateSpace& plant, const lti::StateSpace& controller) {
  if (!plant.D.isZero(0.0)) return InvalidArgument("plant.D", "the plant must be strictly proper");
  if (controller.inputs() != plant.outputs() || controller.outputs() != plant.inputs())
    return InvalidArgument("controller", "does not fit the plant");
  return {};
}

}  // namespace

double PoleHz(Complex pole) { return std::abs(pole) / (2.0 * std::numbers::pi); }
double PoleDamping(Complex pole) {
  const double r = std::abs(pole);
  return r == 0.0 ? 1.0 : -pole.real() / r;
}

StatusOr<ClosedLoopPoles> ClosedLoopEigenvalues(const lti::StateSpace& plant,
                                                const lti::StateSpace& controller) {
  if (Status s = CheckPair(plant, controller); !s.ok()) return s;
  ClosedLoopPoles out;
  out.poles = Eigenvalues(LocusMatrix(plant, controller, 1.0));
  out.abscissa = out.poles.size() ? out.poles.real().maxCoeff() : -1.0;
  out.stable = out.abscissa < 0.0;
  return out;
}

std::vector<Complex> PolesInBand(const Eigen::VectorXcd& poles, double low_hz, double high_hz) {
  std::vector<Complex> band;
  for (const Complex& p : poles)
    if (p.imag() >= 0.0 && PoleHz(p) >= low_hz && PoleHz(p) <= high_hz) band.push_back(p);
  std::sort(band.begin(), band.end(),
            [](const Complex& a, const Complex& b) { return std::abs(a) < std::abs(b); });
  return band;
}

StatusOr<Complex> TrackPole(const lti::StateSpace& plant, const lti::StateSpace& controller,
                            Complex plant_pole) {
  if (Status s = CheckPair(plant, controller); !s.ok()) return s;
  auto nearest = [](const Eigen::VectorXcd& ev, Complex target, double* second) {
    int best = 0;
    double d1 = std::numeric_limits<double>::infinity(), d2 = d1;
    for (int i = 0; i < ev.size(); ++i) {
      const double d = std::abs(ev[i] - target);
      if (d < d1) {
        d2 = d1;
        d1 = d;
        best = i;
      } else if (d < d2) {
        d2 = d;
      }
    }
    *second = d2;
    return best;
  };
  double second = 0.0;
  Eigen::VectorXcd ev = Eigenvalues(LocusMatrix(plant, controller, 0.0));
  Complex pole = ev[nearest(ev, plant_pole, &second)];
  Complex velocity = 0.0;  // d pole / d t of the last accepted step
  double t = 0.0, dt = 0.02;
  for (int step = 0; step < 5000 && t < 1.0; ++step) {
    const double next = std::min(1.0, t + dt);
    const Complex predicted = pole + velocity * (next - t);
    ev = Eigenvalues(LocusMatrix(plant, controller, next));
    const int i = nearest(ev, predicted, &second);
    const double miss = std::abs(ev[i] - predicted);
    if (miss <= 0.5 * second || dt < 1e-7) {
      velocity = (ev[i] - pole) / (next - t);
      pole = ev[i];
      t = next;
      dt = std::min(2.0 * dt, 0.1);
    } else {
      dt *= 0.5;
    }
  }
  if (t < 1.0) return Status(StatusCode::kFailed, "the root locus could not be followed to t = 1");
  return pole;
}

StatusOr<SensitivityDirections> ProcessSensitivityByDirection(const frf::Frf& plant,
                                                              const frf::Frf& controller,
                                                              const Eigen::MatrixXd& u,
                                                              const Eigen::MatrixXd& v, int j) {
  StatusOr<mimo::ClosedLoop> loop = mimo::CloseLoop(plant, controller);
  if (!loop.ok()) return loop.status();
  const frf::Frf& sp = loop->process_sensitivity;
  const int n = sp.outputs, k_points = sp.points();
  std::vector<int> others;
  for (int i = 0; i < n; ++i)
    if (i != j) others.push_back(i);
  Eigen::MatrixXcd u_perp(n, n - 1), v_perp(n, n - 1);
  for (int i = 0; i < n - 1; ++i) {
    u_perp.col(i) = u.col(others[i]).cast<Complex>();
    v_perp.col(i) = v.col(others[i]).cast<Complex>();
  }
  const Eigen::VectorXcd uj = u.col(j).cast<Complex>(), vj = v.col(j).cast<Complex>();
  SensitivityDirections out;
  out.singular_values.resize(k_points, n);
  out.targeted.resize(k_points);
  out.others.resize(k_points, n - 1);
  for (int k = 0; k < k_points; ++k) {
    const Eigen::MatrixXcd m = sp.at(k);
    out.singular_values.row(k) = Eigen::JacobiSVD<Eigen::MatrixXcd>(m).singularValues().transpose();
    out.targeted[k] = std::abs(uj.dot(m * vj));  // dot conjugates uj (real)
    if (n > 1)
      out.others.row(k) = Eigen::JacobiSVD<Eigen::MatrixXcd>(u_perp.adjoint() * m * v_perp)
                              .singularValues()
                              .transpose();
  }
  return out;
}

StatusOr<double> FourBlockPeak(const frf::Frf& shaped_plant, const frf::Frf& shaped_controller) {
  if (Status s =
          frf::SameGrid(shaped_plant, shaped_controller, "shaped_plant", "shaped_controller");
      !s.ok())
    return s;
  const int q = shaped_plant.outputs, m = shaped_plant.inputs;
  double peak = 0.0;
  for (int k = 0; k < shaped_plant.points(); ++k) {
    const Eigen::MatrixXcd p = shaped_plant.at(k), kk = shaped_controller.at(k);
    const Eigen::MatrixXcd inv =
        (Eigen::MatrixXcd::Identity(q, q) - p * kk).partialPivLu().inverse();  // (I - P K)^-1
    Eigen::MatrixXcd left(q + m, q), right(q, q + m);
    left << Eigen::MatrixXcd::Identity(q, q), kk;
    right << Eigen::MatrixXcd::Identity(q, q), p;
    peak =
        std::max(peak, Eigen::JacobiSVD<Eigen::MatrixXcd>(left * inv * right).singularValues()[0]);
  }
  return peak;
}

double MaxInBand(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXXd& values, double low_hz,
                 double high_hz) {
  double peak = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k)
    if (freq_hz[k] >= low_hz && freq_hz[k] <= high_hz && values.cols() > 0)
      peak = std::max(peak, values.row(k).maxCoeff());
  return peak;
}

StatusOr<mimo::NyquistResult> NyquistOfLoop(const frf::Frf& plant, const frf::Frf& controller,
                                            const lti::StateSpace& controller_model) {
  StatusOr<frf::Frf> loop = mimo::LoopGain(plant, controller);
  if (!loop.ok()) return loop.status();
  mimo::NyquistOptions options;
  const Eigen::VectorXcd poles = Eigenvalues(controller_model.A);
  const double scale = poles.size() ? poles.cwiseAbs().maxCoeff() : 1.0;
  for (const Complex& p : poles) {
    const bool unstable = controller_model.discrete() ? std::abs(p) > 1.0 + 1e-12
                                                      : p.real() > 1e-9 * std::max(scale, 1.0);
    if (unstable) ++options.open_loop_unstable_poles;
  }
  return mimo::NyquistStability(*loop, options);
}

}  // namespace servotune::loop_shaping
