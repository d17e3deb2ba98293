#include "servotune/sdk/lti/desired_state.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <complex>
#include <string>

#include "lti/check.h"
#include "servotune/sdk/lti/invariant_subspace.h"

namespace servotune::lti {
namespace {

using Complex = std::complex<double>;

// The first block row [e^(A h), Phi_0(h), ..., Phi_d(h)] of exp(M h), M = [[A, I, 0..], [0, 0, I,
// ..],
// .., [0 .. 0]] (d + 2 blocks): Phi_k(h) = int_0^h e^(A (h - s)) s^k / k! ds, the response to the
// Taylor terms of a polynomial input.
Eigen::MatrixXd TaylorPropagator(const Eigen::MatrixXd& a, int degree, double h) {
  const Eigen::Index n = a.rows(), blocks = degree + 2;
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n * blocks, n * blocks);
  m.topLeftCorner(n, n) = a;
  for (Eigen::Index b = 0; b + 1 < blocks; ++b) m.block(b * n, (b + 1) * n, n, n).setIdentity();
  return Expm(m * h).topRows(n);
}

}  // namespace

Eigen::VectorXcd NormalForm::Zeros() const {
  if (a_eta.size() == 0) return Eigen::VectorXcd(0);
  return Eigen::EigenSolver<Eigen::MatrixXd>(a_eta, false).eigenvalues();
}

StatusOr<NormalForm> ComputeNormalForm(const StateSpace& c) {
  if (Status s = c.Validate("model"); !s.ok()) return s;
  if (c.discrete()) return InvalidArgument("model.sample_time_s", "the model must be continuous");
  const int n = c.states(), m = c.inputs();
  if (c.outputs() != m)
    return InvalidArgument("model", std::to_string(c.outputs()) + " outputs and " +
                                        std::to_string(m) + " inputs: the model must be square");
  if (!c.D.isZero(0.0))
    return InvalidArgument("model.D", "is not zero: the model must be strictly proper");
  Eigen::JacobiSVD<Eigen::MatrixXd> b_svd(c.B, Eigen::ComputeFullU);
  if (m == 0 || b_svd.rank() < m)
    return InvalidArgument("model.B", "has rank " + std::to_string(b_svd.rank()) + " < " +
                                          std::to_string(m) + " inputs");
  NormalForm form;
  form.decoupling.resize(m, m);
  std::vector<Eigen::RowVectorXd> xi_rows, xi_low;
  for (int i = 0; i < m; ++i) {
    Eigen::RowVectorXd row = c.C.row(i);  // c_i A^(k-1)
    int rho = 0;
    for (int k = 1; k <= n && rho == 0; ++k) {
      const Eigen::RowVectorXd gain = row * c.B;
      if (gain.norm() > 1e-10 * row.norm() * c.B.norm()) rho = k;
      if (rho == 0) {
        xi_rows.push_back(row);
        xi_low.push_back(row);
        row = row * c.A;
      } else {
        xi_rows.push_back(row);
        form.decoupling.row(i) = gain;
      }
    }
    if (rho == 0)
      return InvalidArgument("model.C", "output " + std::to_string(i) +
                                            " is not reached by any input (no relative degree)");
    form.relative_degrees.push_back(rho);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> l_svd(form.decoupling);
  const Eigen::VectorXd& lsv = l_svd.singularValues();
  if (!(lsv[m - 1] > 1e-10 * lsv[0]))
    return InvalidArgument("model",
                           "the decoupling matrix [c_i A^(rho_i - 1) B] is singular: the "
                           "model has no vector relative degree, which the desired state "
                           "trajectory (M 2.3) needs");
  const int xi = static_cast<int>(xi_rows.size());
  if (xi > n) return InvalidArgument("model", "the relative degrees add up to more than the order");
  // eta rows: the left null space of B (z B = 0) without the span of the xi rows already in it.
  const Eigen::MatrixXd null_b = b_svd.matrixU().rightCols(n - m);  // n x (n - m), orthonormal
  Eigen::MatrixXd low(static_cast<Eigen::Index>(xi_low.size()), n);
  for (size_t r = 0; r < xi_low.size(); ++r) low.row(static_cast<Eigen::Index>(r)) = xi_low[r];
  Eigen::MatrixXd eta_rows(n - xi, n);
  if (n - xi > 0) {
    const Eigen::MatrixXd k = low * null_b;  // (xi - m) x (n - m), coordinates in null(B^T)
    Eigen::JacobiSVD<Eigen::MatrixXd> k_svd(k.rows() > 0 ? k : Eigen::MatrixXd::Zero(1, n - m),
                                            Eigen::ComputeFullV);
    eta_rows = (null_b * k_svd.matrixV().rightCols(n - xi)).transpose();
  }
  form.t.resize(n, n);
  for (int r = 0; r < xi; ++r) form.t.row(r) = xi_rows[r];
  form.t.bottomRows(n - xi) = eta_rows;
  Eigen::FullPivLU<Eigen::MatrixXd> t_lu(form.t);
  if (!t_lu.isInvertible())
    return InvalidArgument("model",
                           "the normal-form transformation is singular (the model is "
                           "not minimal?)");
  form.t_inverse = t_lu.inverse();
  const Eigen::MatrixXd eta_dynamics = eta_rows * c.A * form.t_inverse;  // eta' = N A x
  form.a_eta_xi = eta_dynamics.leftCols(xi);
  form.a_eta = eta_dynamics.rightCols(n - xi);
  return form;
}

StatusOr<DesiredState> DesiredState::Create(const StateSpace& continuous,
                                            std::vector<PiecewisePolynomial> reference) {
  auto form = ComputeNormalForm(continuous);
  if (!form.ok()) return form.status();
  if (static_cast<int>(reference.size()) != continuous.outputs())
    return InvalidArgument("reference", std::to_string(reference.size()) + " signals for " +
                                            std::to_string(continuous.outputs()) + " outputs");
  DesiredState d;
  d.form_ = *std::move(form);
  d.reference_ = std::move(reference);
  for (const PiecewisePolynomial& r : d.reference_) d.degree_ = std::max(d.degree_, r.degree());
  const int ne = d.form_.eta_size();
  if (ne > 0) {
    // (2.32): stable (Re <= 0) and unstable (Re > 0) zero dynamics.
    auto split = BlockDiagonalize(d.form_.a_eta, InClosedLeftHalfPlane());
    if (!split.ok()) return split.status();
    const Eigen::MatrixXd b = split->t_inverse * d.form_.a_eta_xi;
    d.stable_ = {split->a1, b.topRows(split->k), split->t.leftCols(split->k)};
    d.unstable_ = {split->a2, b.bottomRows(ne - split->k), split->t.rightCols(ne - split->k)};
  }
  return d;
}

Eigen::VectorXd DesiredState::Xi(double t, int k) const {
  Eigen::VectorXd xi(form_.xi_size());
  int row = 0;
  for (size_t i = 0; i < reference_.size(); ++i)
    for (int j = 0; j < form_.relative_degrees[i]; ++j) xi[row++] = reference_[i].Value(t, j + k);
  return xi;
}

Eigen::MatrixXd DesiredState::Propagate(const Part& part, const std::vector<double>& events,
                                        bool backward) const {
  const Eigen::Index dim = part.a.rows(), count = static_cast<Eigen::Index>(events.size());
  Eigen::MatrixXd eta = Eigen::MatrixXd::Zero(dim, count);
  if (dim == 0 || count == 0) return eta;
  std::map<double, Eigen::MatrixXd> propagators;  // by step length: steps repeat on a grid
  auto step = [&](Eigen::Index at, Eigen::Index to) {
    const double h = events[to] - events[at];
    auto found = propagators.find(h);
    if (found == propagators.end())
      found = propagators.emplace(h, TaylorPropagator(part.a, degree_, h)).first;
    const Eigen::MatrixXd& p = found->second;
    // The forced response over [t_a, t_b): sum_k Phi_k(h) A_xi xi^(k)(t_a+).
    Eigen::VectorXd forced = Eigen::VectorXd::Zero(dim);
    for (int k = 0; k <= degree_; ++k)
      forced += p.middleCols((k + 1) * dim, dim) * (part.a_xi * Xi(events[at], k));
    return std::pair<Eigen::MatrixXd, Eigen::VectorXd>(p.leftCols(dim), forced);
  };
  if (!backward) {
    // From rest before the first breakpoint (the reference is zero there).
    for (Eigen::Index e = 0; e + 1 < count; ++e) {
      auto [transition, forced] = step(e, e + 1);
      eta.col(e + 1) = transition * eta.col(e) + forced;
    }
  } else {
    // From the steady state at the final rest: 0 = A eta + A_xi xi_end.
    eta.col(count - 1) = -part.a.partialPivLu().solve(part.a_xi * Xi(events[count - 1], 0));
    for (Eigen::Index e = count - 1; e > 0; --e) {
      auto [transition, forced] = step(e - 1, e);
      eta.col(e - 1) = transition.partialPivLu().solve(eta.col(e) - forced);
    }
  }
  return eta;
}

Eigen::MatrixXd DesiredState::At(const std::vector<double>& times) const {
  const int n = static_cast<int>(form_.t.rows()), nx = form_.xi_size();
  Eigen::MatrixXd x(n, static_cast<Eigen::Index>(times.size()));
  if (times.empty()) return x;
  std::vector<double> events(times);
  for (const PiecewisePolynomial& r : reference_) {
    const std::vector<double> b = r.Breakpoints();
    events.insert(events.end(), b.begin(), b.end());
  }
  std::sort(events.begin(), events.end());
  events.erase(std::unique(events.begin(), events.end()), events.end());
  const Eigen::MatrixXd eta_s = Propagate(stable_, events, false);
  const Eigen::MatrixXd eta_u = Propagate(unstable_, events, true);
  Eigen::VectorXd state(n);
  for (size_t i = 0; i < times.size(); ++i) {
    const Eigen::Index e =
        std::lower_bound(events.begin(), events.end(), times[i]) - events.begin();
    state.head(nx) = Xi(times[i], 0);
    Eigen::VectorXd eta = Eigen::VectorXd::Zero(n - nx);
    if (stable_.a.rows() > 0) eta += stable_.basis * eta_s.col(e);
    if (unstable_.a.rows() > 0) eta += unstable_.basis * eta_u.col(e);
    state.tail(n - nx) = eta;
    x.col(static_cast<Eigen::Index>(i)) = form_.t_inverse * state;
  }
  return x;
}

Eigen::VectorXcd DesiredState::Phasor(const Eigen::VectorXcd& r, double omega_rad_s) const {
  const int n = static_cast<int>(form_.t.rows()), nx = form_.xi_size();
  const Complex jw(0.0, omega_rad_s);
  Eigen::VectorXcd state(n);
  int row = 0;
  for (size_t i = 0; i < form_.relative_degrees.size(); ++i) {
    Complex power = 1.0;
    for (int j = 0; j < form_.relative_degrees[i]; ++j, power *= jw)
      state[row++] = power * r[static_cast<Eigen::Index>(i)];
  }
  if (n > nx) {
    Eigen::MatrixXcd resolvent = -form_.a_eta.cast<Complex>();
    resolvent.diagonal().array() += jw;
    state.tail(n - nx) =
        resolvent.partialPivLu().solve(form_.a_eta_xi.cast<Complex>() * state.head(nx));
  }
  return form_.t_inverse.cast<Complex>() * state;
}

}  // namespace servotune::lti
