#include "servotune/sdk/lti/state_space.h"

#include <cmath>
#include <numbers>

#include "lti/check.h"
#include "servotune/sdk/lti/interconnect.h"
#include "servotune/sdk/lti/polynomial.h"

namespace servotune::lti {

namespace {

Status CheckMatrix(const std::string& field, const Eigen::MatrixXd& m, Eigen::Index rows,
                   Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols)
    return InvalidArgument(field, "is " + std::to_string(m.rows()) + " x " +
                                      std::to_string(m.cols()) + ", expected " +
                                      std::to_string(rows) + " x " + std::to_string(cols));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      if (!std::isfinite(m(i, j)))
        return InvalidArgument(field + "(" + std::to_string(i) + ", " + std::to_string(j) + ")",
                               Number(m(i, j)) + " is not finite");
  return {};
}

}  // namespace

Status StateSpace::Validate(const std::string& field) const {
  const Eigen::Index n = A.rows(), m = B.cols(), p = C.rows();
  if (Status s = CheckMatrix(internal::Join(field, "A"), A, n, n); !s.ok()) return s;
  if (Status s = CheckMatrix(internal::Join(field, "B"), B, n, m); !s.ok()) return s;
  if (Status s = CheckMatrix(internal::Join(field, "C"), C, p, n); !s.ok()) return s;
  if (Status s = CheckMatrix(internal::Join(field, "D"), D, p, m); !s.ok()) return s;
  return internal::CheckNonNegative(internal::Join(field, "sample_time_s"), sample_time_s);
}

namespace {

// r_m(M) = (V - U)^-1 (V + U) with U the odd and V the even part of the degree-m Pade numerator.
Eigen::MatrixXd PadeLowOrder(const Eigen::MatrixXd& m, const double* b, int degree) {
  const Eigen::Index n = m.rows();
  const Eigen::MatrixXd m2 = m * m;
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(n, n);  // M^(2k)
  Eigen::MatrixXd u_even = Eigen::MatrixXd::Zero(n, n), v = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; 2 * k <= degree; ++k) {
    v += b[2 * k] * power;
    if (2 * k + 1 <= degree) u_even += b[2 * k + 1] * power;
    power = power * m2;
  }
  const Eigen::MatrixXd u = m * u_even;
  return (v - u).partialPivLu().solve(v + u);
}

Eigen::MatrixXd Pade13(const Eigen::MatrixXd& m) {
  static constexpr double b[] = {64764752532480000.0,
                                 32382376266240000.0,
                                 7771770303897600.0,
                                 1187353796428800.0,
                                 129060195264000.0,
                                 10559470521600.0,
                                 670442572800.0,
                                 33522128640.0,
                                 1323241920.0,
                                 40840800.0,
                                 960960.0,
                                 16380.0,
                                 182.0,
                                 1.0};
  const Eigen::Index n = m.rows();
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd m2 = m * m, m4 = m2 * m2, m6 = m4 * m2;
  const Eigen::MatrixXd u = m * (m6 * (b[13] * m6 + b[11] * m4 + b[9] * m2) + b[7] * m6 +
                                 b[5] * m4 + b[3] * m2 + b[1] * id);
  const Eigen::MatrixXd v =
      m6 * (b[12] * m6 + b[10] * m4 + b[8] * m2) + b[6] * m6 + b[4] * m4 + b[2] * m2 + b[0] * id;
  return (v - u).partialPivLu().solve(v + u);
}

}  // namespace

Eigen::MatrixXd Expm(const Eigen::MatrixXd& m) {
  static constexpr double b3[] = {120.0, 60.0, 12.0, 1.0};
  static constexpr double b5[] = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
  static constexpr double b7[] = {17297280.0, 8648640.0, 1995840.0, 277200.0,
                                  25200.0,    1512.0,    56.0,      1.0};
  static constexpr double b9[] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0,
                                  30270240.0,    2162160.0,    110880.0,     3960.0,
                                  90.0,          1.0};
  // theta_m of Higham (2005), Table 2.3: the largest 1-norm for which r_m is accurate to unit
  // round-off in double precision.
  constexpr double theta3 = 1.495585217958292e-2, theta5 = 2.539398330063230e-1,
                   theta7 = 9.504178996162932e-1, theta9 = 2.097847961257068e+0,
                   theta13 = 5.371920351148152e+0;
  if (m.size() == 0) return m;
  const double norm1 = m.cwiseAbs().colwise().sum().maxCoeff();
  if (norm1 <= theta3) return PadeLowOrder(m, b3, 3);
  if (norm1 <= theta5) return PadeLowOrder(m, b5, 5);
  if (norm1 <= theta7) return PadeLowOrder(m, b7, 7);
  if (norm1 <= theta9) return PadeLowOrder(m, b9, 9);
  // e^M = (e^(M / 2^s))^(2^s) with ||M / 2^s||_1 <= theta_13.
  const int s = std::max(0, static_cast<int>(std::ceil(std::log2(norm1 / theta13))));
  Eigen::MatrixXd x = Pade13(m / std::ldexp(1.0, s));
  for (int i = 0; i < s; ++i) x = x * x;
  return x;
}

StatusOr<StateSpace> ZohDiscretize(const StateSpace& continuous, double sample_time_s) {
  if (Status s = continuous.Validate("model"); !s.ok()) return s;
  if (continuous.discrete())
    return InvalidArgument("model.sample_time_s",
                           Number(continuous.sample_time_s) + ": the model is already discrete");
  if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  const Eigen::Index n = continuous.states(), m = continuous.inputs();
  Eigen::MatrixXd block = Eigen::MatrixXd::Zero(n + m, n + m);
  block.topLeftCorner(n, n) = continuous.A * sample_time_s;
  block.topRightCorner(n, m) = continuous.B * sample_time_s;
  const Eigen::MatrixXd e = Expm(block);
  StateSpace d;
  d.A = e.topLeftCorner(n, n);
  d.B = e.topRightCorner(n, m);
  d.C = continuous.C;
  d.D = continuous.D;
  d.sample_time_s = sample_time_s;
  return d;
}

StatusOr<StateSpace> IntegratorChain(int n) {
  if (n < 1) return InvalidArgument("n", std::to_string(n) + " is not at least 1");
  StateSpace c;
  c.A = Eigen::MatrixXd::Zero(n, n);
  c.A.diagonal(1).setOnes();
  c.B = Eigen::MatrixXd::Zero(n, 1);
  c.B(n - 1, 0) = 1.0;
  c.C = Eigen::MatrixXd::Zero(1, n);
  c.C(0, 0) = 1.0;
  c.D = Eigen::MatrixXd::Zero(1, 1);
  return c;
}

StatusOr<StateSpace> IntegratorChainZoh(int n, double sample_time_s) {
  if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  StatusOr<StateSpace> chain = IntegratorChain(n);
  if (!chain.ok()) return chain.status();
  StateSpace d = *std::move(chain);
  // T^k / k! for k = 0..n.
  Eigen::VectorXd taylor(n + 1);
  taylor[0] = 1.0;
  for (int k = 1; k <= n; ++k) taylor[k] = taylor[k - 1] * sample_time_s / k;
  d.A.setZero();
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) d.A(i, j) = taylor[j - i];
  for (int i = 0; i < n; ++i) d.B(i, 0) = taylor[n - i];
  d.sample_time_s = sample_time_s;
  return d;
}

StatusOr<StateSpace> Lift(const StateSpace& discrete, int n) {
  if (Status s = discrete.Validate("model"); !s.ok()) return s;
  if (!discrete.discrete())
    return InvalidArgument("model.sample_time_s", "0: lifting needs a discrete model");
  if (n < 1) return InvalidArgument("n", std::to_string(n) + " is not at least 1");
  const Eigen::Index nx = discrete.states(), m = discrete.inputs(), p = discrete.outputs();
  std::vector<Eigen::MatrixXd> a_power(n + 1);  // A_d^k
  a_power[0] = Eigen::MatrixXd::Identity(nx, nx);
  for (int k = 1; k <= n; ++k) a_power[k] = a_power[k - 1] * discrete.A;
  StateSpace l;
  l.A = a_power[n];
  l.B.resize(nx, n * m);
  for (int j = 0; j < n; ++j) l.B.middleCols(j * m, m) = a_power[n - 1 - j] * discrete.B;
  l.C.resize(n * p, nx);
  l.D = Eigen::MatrixXd::Zero(n * p, n * m);
  for (int i = 0; i < n; ++i) {
    l.C.middleRows(i * p, p) = discrete.C * a_power[i];
    l.D.block(i * p, i * m, p, m) = discrete.D;
    for (int j = 0; j < i; ++j)
      l.D.block(i * p, j * m, p, m) = discrete.C * a_power[i - j - 1] * discrete.B;
  }
  l.sample_time_s = n * discrete.sample_time_s;
  return l;
}

namespace {

// X = (lambda I - H)^-1 R for an upper Hessenberg H, overwriting R: Gaussian elimination of the one
// subdiagonal with row interchanges (Laub, "Efficient multivariable frequency response
// computations", IEEE TAC 26(2), 1981), O(n^2) per right-hand side instead of O(n^3).
void HessenbergSolve(const Eigen::MatrixXd& h, Complex lambda, Eigen::MatrixXcd* m,
                     Eigen::MatrixXcd* r) {
  const Eigen::Index n = h.rows();
  *m = -h.cast<Complex>();
  m->diagonal().array() += lambda;
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    if (std::norm((*m)(k + 1, k)) > std::norm((*m)(k, k))) {
      m->row(k).tail(n - k).swap(m->row(k + 1).tail(n - k));
      r->row(k).swap(r->row(k + 1));
    }
    if ((*m)(k + 1, k) == 0.0) continue;
    const Complex l = (*m)(k + 1, k) / (*m)(k, k);
    m->row(k + 1).tail(n - k - 1) -= l * m->row(k).tail(n - k - 1);
    r->row(k + 1) -= l * r->row(k);
  }
  m->triangularView<Eigen::Upper>().solveInPlace(*r);
}

}  // namespace

StatusOr<frf::Frf> FrequencyResponse(const StateSpace& model, const Eigen::ArrayXd& freq_hz) {
  if (Status s = model.Validate("model"); !s.ok()) return s;
  if (Status s = internal::CheckGrid(freq_hz); !s.ok()) return s;
  const Eigen::Index n = model.states();
  frf::Frf out(freq_hz, model.outputs(), model.inputs());
  out.sample_time_s = model.sample_time_s;
  // On the balanced realisation (an exact power-of-two state scaling, so a badly scaled model
  // loses no accuracy in the orthogonal reduction) A = Q H Q^T once; then
  // C (lambda I - A)^-1 B = (C Q) (lambda I - H)^-1 (Q^T B).
  const StateSpace balanced = BalanceStates(model).model;
  Eigen::MatrixXd h = balanced.A, qb = balanced.B, cq = balanced.C;
  if (n > 2) {
    const Eigen::HessenbergDecomposition<Eigen::MatrixXd> hessenberg(balanced.A);
    h = hessenberg.matrixH();
    const Eigen::MatrixXd q = hessenberg.matrixQ();
    qb = q.transpose() * balanced.B;
    cq = balanced.C * q;
  }
  const Eigen::MatrixXcd c = cq.cast<Complex>(), d = model.D.cast<Complex>();
  Eigen::MatrixXcd work(n, n), x(n, model.inputs());
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    const double w = 2.0 * std::numbers::pi * freq_hz[k];
    const Complex lambda =
        model.discrete() ? std::polar(1.0, w * model.sample_time_s) : Complex(0.0, w);
    x = qb.cast<Complex>();
    HessenbergSolve(h, lambda, &work, &x);
    out.set(static_cast<int>(k), c * x + d);
  }
  return out;
}

}  // namespace servotune::lti
