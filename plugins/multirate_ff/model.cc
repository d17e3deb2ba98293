#include "model.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/text.h"

namespace servotune::multirate_ff {
namespace {

std::string Index(const std::string& field, int i) { return field + "[" + std::to_string(i) + "]"; }

StatusOr<Eigen::MatrixXd> ReadMatrix(const v1::RealMatrix& m, const std::string& field) {
  if (m.rows() == 0 || m.cols() == 0) return InvalidArgument(field, "is empty");
  return ReadRealMatrix(m, field);
}

StatusOr<Model> ReadModal(const google::protobuf::RepeatedPtrField<v1::IlcSimMode>& modes,
                          const std::string& field) {
  const int nm = modes.size();
  const int nu = modes[0].b_size(), ny = modes[0].c_size();
  Model model;
  model.modal = true;
  model.modes = nm;
  lti::StateSpace& c = model.continuous;
  c.A = Eigen::MatrixXd::Zero(2 * nm, 2 * nm);
  c.B = Eigen::MatrixXd::Zero(2 * nm, nu);
  c.C = Eigen::MatrixXd::Zero(ny, 2 * nm);
  c.D = Eigen::MatrixXd::Zero(ny, nu);
  for (int i = 0; i < nm; ++i) {
    const v1::IlcSimMode& mode = modes[i];
    const std::string at = Index(field, i);
    if (!(std::isfinite(mode.omega_hz()) && mode.omega_hz() >= 0.0))
      return InvalidArgument(at + ".omega_hz",
                             Number(mode.omega_hz()) + " is negative or not finite");
    if (!(std::isfinite(mode.zeta()) && mode.zeta() >= 0.0))
      return InvalidArgument(at + ".zeta", Number(mode.zeta()) + " is negative or not finite");
    if (mode.b_size() != nu)
      return InvalidArgument(
          at + ".b", std::to_string(mode.b_size()) + " values, mode 0 has " + std::to_string(nu));
    if (mode.c_size() != ny)
      return InvalidArgument(
          at + ".c", std::to_string(mode.c_size()) + " values, mode 0 has " + std::to_string(ny));
    // (2.66): q'' = -w^2 q - 2 zeta w q' + b u, y += c q.
    const double w = 2.0 * std::numbers::pi * mode.omega_hz();
    c.A(2 * i, 2 * i + 1) = 1.0;
    c.A(2 * i + 1, 2 * i) = -w * w;
    c.A(2 * i + 1, 2 * i + 1) = -2.0 * mode.zeta() * w;
    for (int u = 0; u < nu; ++u) {
      if (!std::isfinite(mode.b(u))) return InvalidArgument(Index(at + ".b", u), "not finite");
      c.B(2 * i + 1, u) = mode.b(u);
    }
    for (int y = 0; y < ny; ++y) {
      if (!std::isfinite(mode.c(y))) return InvalidArgument(Index(at + ".c", y), "not finite");
      c.C(y, 2 * i) = mode.c(y);
    }
  }
  return model;
}

StatusOr<Model> ReadTransferFunction(const v1::MultirateFfTransferFunction& tf,
                                     const std::string& field) {
  std::vector<double> num(tf.num().begin(), tf.num().end()), den(tf.den().begin(), tf.den().end());
  for (const auto& [values, name] : {std::pair{&num, ".num"}, std::pair{&den, ".den"}}) {
    for (size_t i = 0; i < values->size(); ++i)
      if (!std::isfinite((*values)[i]))
        return InvalidArgument(Index(field + name, static_cast<int>(i)), "not finite");
  }
  while (!num.empty() && num.front() == 0.0) num.erase(num.begin());
  if (den.empty() || den.front() == 0.0)
    return InvalidArgument(field + ".den", "the leading coefficient must be nonzero");
  if (num.empty()) return InvalidArgument(field + ".num", "is zero");
  const int n = static_cast<int>(den.size()) - 1, m = static_cast<int>(num.size()) - 1;
  if (m >= n)
    return InvalidArgument(field + ".num", "degree " + std::to_string(m) + " is not below the " +
                                               "denominator's " + std::to_string(n) +
                                               ": the model must be strictly proper");
  // (2.27): controllable canonical form, x = [x_0 .. x_(n-1)], y = sum_k b_k x_k.
  Model model;
  lti::StateSpace& c = model.continuous;
  c.A = Eigen::MatrixXd::Zero(n, n);
  c.A.diagonal(1).setOnes();
  for (int k = 0; k < n; ++k) c.A(n - 1, k) = -den[n - k] / den[0];
  c.B = Eigen::MatrixXd::Zero(n, 1);
  c.B(n - 1, 0) = 1.0;
  c.C = Eigen::MatrixXd::Zero(1, n);
  for (int k = 0; k <= m; ++k) c.C(0, k) = num[m - k] / den[0];
  c.D = Eigen::MatrixXd::Zero(1, 1);
  return model;
}

}  // namespace

std::vector<int> Model::ModeStates(const std::vector<int>& selected) const {
  std::vector<int> states;
  for (int mode : selected) {
    states.push_back(2 * mode);
    states.push_back(2 * mode + 1);
  }
  return states;
}

StatusOr<Model> ReadModel(const v1::MultirateFfModel& model, const std::string& field) {
  const int given =
      (model.modes_size() > 0) + model.has_state_space() + model.has_transfer_function();
  if (given != 1)
    return InvalidArgument(field, "give exactly one of modes, state_space and transfer_function (" +
                                      std::to_string(given) + " given)");
  StatusOr<Model> read = Model{};
  if (model.modes_size() > 0) {
    read = ReadModal(model.modes(), field + ".modes");
  } else if (model.has_transfer_function()) {
    read = ReadTransferFunction(model.transfer_function(), field + ".transfer_function");
  } else {
    const std::string at = field + ".state_space";
    auto a = ReadMatrix(model.state_space().a(), at + ".a");
    if (!a.ok()) return a.status();
    auto b = ReadMatrix(model.state_space().b(), at + ".b");
    if (!b.ok()) return b.status();
    auto c = ReadMatrix(model.state_space().c(), at + ".c");
    if (!c.ok()) return c.status();
    Model m;
    m.continuous = {*a, *b, *c, Eigen::MatrixXd::Zero(c->rows(), b->cols()), 0.0};
    if (Status s = m.continuous.Validate(at); !s.ok()) return s;
    read = m;
  }
  if (!read.ok()) return read.status();
  const lti::StateSpace& c = read->continuous;
  if (c.inputs() < 1 || c.inputs() != c.outputs())
    return InvalidArgument(field, std::to_string(c.outputs()) + " outputs and " +
                                      std::to_string(c.inputs()) +
                                      " inputs: the model must be square");
  return read;
}

double FastestMode(const lti::StateSpace& continuous) {
  if (continuous.states() == 0) return 0.0;
  const Eigen::VectorXcd poles =
      Eigen::EigenSolver<Eigen::MatrixXd>(continuous.A, false).eigenvalues();
  return poles.imag().cwiseAbs().maxCoeff();
}

}  // namespace servotune::multirate_ff
