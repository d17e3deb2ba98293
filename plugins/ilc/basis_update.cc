#include "basis_update.h"

#include <cmath>
#include <limits>

namespace servotune::ilc {

StatusOr<int> BasisOrder(const std::string& name) {
  static const char* kNames[] = {"position", "velocity", "acceleration", "jerk", "snap"};
  for (int order = 0; order < 5; ++order) {
    if (name == kNames[order]) return order;
  }
  return InvalidArgument("basis", "'" + name +
                                      "' is not one of position, velocity, acceleration, jerk, "
                                      "snap");
}

std::vector<ParameterIndex> Parameterization(Structure structure, int axes, int bases) {
  std::vector<ParameterIndex> parameters;
  for (int input = 0; input < axes; ++input) {
    for (int output = 0; output < axes; ++output) {
      if (structure == Structure::kDiagonal && output != input) continue;
      for (int b = 0; b < bases; ++b) parameters.push_back({input, output, b});
    }
  }
  return parameters;
}

StatusOr<BasisFunctions> MakeBasisFunctions(const std::vector<ReferenceSamples>& reference,
                                            const std::vector<int>& orders,
                                            Differentiator differentiator, double sample_time_s) {
  BasisFunctions basis;
  basis.orders = orders;
  for (size_t o = 0; o < reference.size(); ++o) {
    Eigen::MatrixXd psi(reference[o].rows(), static_cast<Eigen::Index>(orders.size()));
    for (size_t b = 0; b < orders.size(); ++b) {
      auto column = Differentiate(differentiator, reference[o], orders[b], sample_time_s);
      if (!column.ok()) return column.status();
      psi.col(static_cast<Eigen::Index>(b)) = *column;
    }
    basis.psi.push_back(std::move(psi));
  }
  return basis;
}

Eigen::MatrixXd Feedforward(const std::vector<ParameterIndex>& parameters,
                            const BasisFunctions& basis, int inputs, const Eigen::VectorXd& theta) {
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(inputs, basis.samples());
  for (size_t p = 0; p < parameters.size(); ++p) {
    const ParameterIndex& at = parameters[p];
    u.row(at.input) +=
        theta[static_cast<Eigen::Index>(p)] * basis.psi[at.output].col(at.basis).transpose();
  }
  return u;
}

namespace {

// min x'A x - 2 c'x + eps |x - x_j|^2 subject to -1 <= J x <= 1 (rows scaled by u_max), by Ipopt.
Eigen::VectorXd SolveConstrainedQp(const Eigen::MatrixXd& a, const Eigen::VectorXd& c,
                                   const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& x_j,
                                   const nlp::Options& options, nlp::Summary* summary) {
  // A tiny pull towards theta_j keeps unexcited parameters where they are (A singular there).
  const double eps = 1e-9;
  const Eigen::Index n = a.rows();
  const Eigen::MatrixXd hessian = 2.0 * (a + eps * Eigen::MatrixXd::Identity(n, n));
  nlp::Problem problem;
  problem.num_variables = static_cast<int>(n);
  problem.num_constraints = static_cast<int>(jacobian.rows());
  problem.constraint_lower = -Eigen::VectorXd::Ones(jacobian.rows());
  problem.constraint_upper = Eigen::VectorXd::Ones(jacobian.rows());
  problem.objective = [&](const Eigen::VectorXd& x, double* f) {
    *f = x.dot(a * x) - 2.0 * c.dot(x) + eps * (x - x_j).squaredNorm();
    return true;
  };
  problem.gradient = [&](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
    g = 2.0 * (a * x - c) + 2.0 * eps * (x - x_j);
    return true;
  };
  problem.constraints = [&](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
    g = jacobian * x;
    return true;
  };
  problem.dense_jacobian = [&](const Eigen::VectorXd&, Eigen::MatrixXd* j) {
    *j = jacobian;
    return true;
  };
  problem.dense_hessian = [&](const Eigen::VectorXd&, double sigma, const Eigen::VectorXd&,
                              Eigen::MatrixXd* h) {
    *h = sigma * hessian;
    return true;
  };
  // Start inside the limits: theta_j shrunk until it meets them.
  const double peak = (jacobian * x_j).cwiseAbs().maxCoeff();
  const Eigen::VectorXd x0 = peak > 0.99 ? Eigen::VectorXd(x_j * (0.99 / peak)) : x_j;
  nlp::Solution solution;
  nlp::Solve(options, problem, x0, &solution, summary);
  return solution.x;
}

}  // namespace

StatusOr<BasisUpdate> UpdateParameters(const std::vector<ParameterIndex>& parameters,
                                       const BasisFunctions& basis,
                                       const std::vector<ProcessSensitivity>& model,
                                       const Weights& weights, const Eigen::VectorXd& theta_j,
                                       const Eigen::MatrixXd& error_j,
                                       const BasisUpdateOptions& options) {
  const int axes = static_cast<int>(model.size());
  const Eigen::Index samples = basis.samples();
  const Eigen::Index count = static_cast<Eigen::Index>(parameters.size());
  if (theta_j.size() != count) {
    return InvalidArgument("theta", std::to_string(theta_j.size()) + " values for " +
                                        std::to_string(count) + " parameters");
  }
  if (error_j.rows() != axes || error_j.cols() != samples) {
    return InvalidArgument("error", std::to_string(error_j.rows()) + " x " +
                                        std::to_string(error_j.cols()) + " is not " +
                                        std::to_string(axes) + " x " + std::to_string(samples));
  }
  // Column p of Psi is psi_{output, basis} on input parameters[p].input, and SG Psi's column is
  // SG_input psi_{output, basis} on that same output (the update model is diagonal). Parameters
  // come grouped by input (Parameterization): filter one input's columns at a time.
  auto psi = [&](Eigen::Index p) {
    return basis.psi[parameters[p].output].col(parameters[p].basis);
  };
  // (5.35)/(5.36): A = Psi'(SG' W_e SG + W_ff + W_dff) Psi, with its W_ff and W_dff parts; only
  // parameters on the same input meet.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(count, count);
  Eigen::MatrixXd p_ff = a, p_dff = a;
  Eigen::VectorXd gradient_e = Eigen::VectorXd::Zero(count);  // Psi' SG' W_e e_j
  std::vector<std::pair<Eigen::Index, Eigen::Index>> groups;  // [first, last) per input
  Eigen::MatrixXd gram;
  Eigen::VectorXd cross;
  for (Eigen::Index first = 0; first < count;) {
    const int i = parameters[first].input;
    Eigen::Index last = first;
    while (last < count && parameters[last].input == i) ++last;
    for (const auto& group : groups) {
      if (parameters[group.first].input == i) {
        return InvalidArgument("parameters", "the parameters of input " + std::to_string(i) +
                                                 " are not contiguous (use Parameterization)");
      }
    }
    groups.emplace_back(first, last);
    std::vector<const double*> columns;
    for (Eigen::Index p = first; p < last; ++p) columns.push_back(psi(p).data());
    const Eigen::VectorXd e_i = error_j.row(i).transpose();
    model[i].GramOfColumns(columns, samples, e_i.data(), &gram, &cross);
    const Eigen::Index m = last - first;
    gradient_e.segment(first, m) = weights.error[i] * cross;
    for (Eigen::Index p = first; p < last; ++p) {
      for (Eigen::Index q = first; q <= p; ++q) {
        const double psi_psi = psi(p).dot(psi(q));
        p_ff(p, q) = p_ff(q, p) = weights.feedforward[i] * psi_psi;
        p_dff(p, q) = p_dff(q, p) = weights.feedforward_change[i] * psi_psi;
        if (p == q && weights.feedforward_basis.size() > 0) {
          p_ff(p, p) += weights.feedforward_basis[parameters[p].basis] * psi_psi;
        }
        if (p == q && weights.feedforward_change_basis.size() > 0) {
          p_dff(p, p) += weights.feedforward_change_basis[parameters[p].basis] * psi_psi;
        }
        a(p, q) = a(q, p) =
            weights.error[i] * gram(p - first, q - first) + p_ff(p, q) + p_dff(p, q);
      }
    }
    first = last;
  }
  // Columns differ by orders of magnitude (snap vs position): solve in scaled parameters
  // theta = S^-1 x with unit diagonal; an unexcited parameter (zero column) keeps scale 1.
  Eigen::VectorXd scale(count);
  for (Eigen::Index p = 0; p < count; ++p) scale[p] = a(p, p) > 0 ? std::sqrt(a(p, p)) : 1.0;
  const Eigen::VectorXd inverse_scale = scale.cwiseInverse();
  const Eigen::MatrixXd a_scaled = inverse_scale.asDiagonal() * a * inverse_scale.asDiagonal();
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(a_scaled);
  cod.setThreshold(1e-12);

  BasisUpdate update;
  update.rank = static_cast<int>(cod.rank());
  // (5.34) as theta_{j+1} = theta_j + A^+ (Psi'SG'W_e e_j - Psi'W_ff Psi theta_j), the
  // minimum-norm solution when A is singular.
  const Eigen::VectorXd step_rhs = gradient_e - p_ff * theta_j;
  const Eigen::VectorXd step =
      inverse_scale.cwiseProduct(cod.solve(inverse_scale.cwiseProduct(step_rhs)));
  update.theta = theta_j + step;

  if (options.max_abs_input.size() > 0) {
    // The same criterion with |u_ff,i[k]| <= u_max,i: minimise x'A_s x - 2 c_s'x.
    const Eigen::VectorXd c = step_rhs + a * theta_j;
    Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(axes * samples, count);
    for (Eigen::Index p = 0; p < count; ++p) {
      const int i = parameters[p].input;
      jacobian.block(i * samples, p, samples, 1) =
          psi(p) * (inverse_scale[p] / options.max_abs_input[i]);
    }
    const Eigen::VectorXd x =
        SolveConstrainedQp(a_scaled, inverse_scale.cwiseProduct(c), jacobian,
                           scale.cwiseProduct(theta_j), options.solver, &update.summary);
    update.constrained = true;
    if (x.size() == count) update.theta = inverse_scale.cwiseProduct(x);
  }

  update.feedforward = Feedforward(parameters, basis, axes, update.theta);
  // (5.31): e_{j+1} = e_j - SG Psi (theta_{j+1} - theta_j), one filtering per input.
  update.predicted_error = error_j;
  const Eigen::VectorXd change = update.theta - theta_j;
  for (const auto& [first, last] : groups) {
    const int i = parameters[first].input;
    Eigen::VectorXd du = Eigen::VectorXd::Zero(samples);
    for (Eigen::Index p = first; p < last; ++p) du += change[p] * psi(p);
    update.predicted_error.row(i) -= model[i].Apply(du).transpose();
  }
  // (5.38): sigma_max(A^-1 Psi'W_dff Psi), A^+ on the excited subspace.
  const Eigen::MatrixXd a_pinv =
      inverse_scale.asDiagonal() * cod.pseudoInverse() * inverse_scale.asDiagonal();
  const Eigen::MatrixXd iteration = a_pinv * p_dff;
  update.convergence_value = iteration.isZero(0.0)
                                 ? 0.0
                                 : Eigen::JacobiSVD<Eigen::MatrixXd>(iteration).singularValues()[0];
  return update;
}

}  // namespace servotune::ilc
