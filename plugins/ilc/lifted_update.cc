#include "lifted_update.h"

#include <cholmod.h>

#include <cmath>
#include <memory>

#include "servotune/sdk/nlp/solver.h"

namespace servotune::ilc {
namespace {

// One CHOLMOD workspace and factor; freed in reverse order of creation.
class BandedCholesky {
 public:
  BandedCholesky() {
    cholmod_start(&common_);
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_NATURAL;
    common_.postorder = false;
    // Simplicial LL': with the reference BLAS of this platform it beats the supernodal factor on
    // bands of 100-200 (measured: 97 vs 155 ms at N = 8192, b = 159).
    common_.supernodal = CHOLMOD_SIMPLICIAL;
    common_.final_ll = true;
  }
  ~BandedCholesky() {
    if (matrix_ != nullptr) cholmod_free_sparse(&matrix_, &common_);
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }
  BandedCholesky(const BandedCholesky&) = delete;
  BandedCholesky& operator=(const BandedCholesky&) = delete;

  // M = w_e J'J + diagonal * I (upper triangle) for an N x N J whose impulse response h (N
  // samples) is cut after h[band].
  Status Factorize(const Eigen::VectorXd& h, int band, double w_e, double diagonal,
                   const std::string& field) {
    const Eigen::Index n = h.size();
    size_t nnz = 0;
    for (Eigen::Index q = 0; q < n; ++q)
      nnz += static_cast<size_t>(std::min<Eigen::Index>(band, q) + 1);
    cholmod_sparse* m = cholmod_allocate_sparse(n, n, nnz, /*sorted=*/1, /*packed=*/1,
                                                /*stype=*/1, CHOLMOD_REAL, &common_);
    if (m == nullptr) return StatusAt(StatusCode::kInternal, field, "CHOLMOD could not allocate M");
    int* start = static_cast<int*>(m->p);
    int* row = static_cast<int*>(m->i);
    double* value = static_cast<double*>(m->x);
    start[0] = 0;
    for (Eigen::Index q = 0; q < n; ++q) {
      start[q + 1] = start[q] + static_cast<int>(std::min<Eigen::Index>(band, q) + 1);
    }
    // (J'J)(p, q) = sum_{l=0}^{N-1-q} h[l] h[l + q - p]: the full autocorrelation of h except in
    // the last b columns, where the sum is cut by the end of the trial. Walk q downwards and keep
    // the partial sums tail[d] = sum_{l <= N-1-q} h[l] h[l+d].
    Eigen::VectorXd tail = Eigen::VectorXd::Zero(band + 1);
    for (Eigen::Index q = n - 1; q >= 0; --q) {
      const Eigen::Index l = n - 1 - q;
      if (l <= band) {
        for (Eigen::Index d = 0; d + l <= band; ++d) tail[d] += h[l] * h[l + d];
      }
      const Eigen::Index reach = std::min<Eigen::Index>(band, q);
      for (Eigen::Index d = 0; d <= reach; ++d) {
        const int at = start[q] + static_cast<int>(reach - d);  // row q - d, rows ascending
        row[at] = static_cast<int>(q - d);
        value[at] = w_e * tail[d] + (d == 0 ? diagonal : 0.0);
      }
    }
    // The pattern depends on (N, band) only: analyse once, refactorise for every axis.
    if (factor_ == nullptr) factor_ = cholmod_analyze(m, &common_);
    const bool analysed = factor_ != nullptr;
    if (analysed) cholmod_factorize(m, factor_, &common_);
    if (matrix_ != nullptr) cholmod_free_sparse(&matrix_, &common_);
    matrix_ = m;  // kept for Multiply() and the constrained QP's Hessian
    if (!analysed || common_.status < CHOLMOD_OK) {
      return StatusAt(StatusCode::kFailed, field,
                      "CHOLMOD failed (status " + std::to_string(common_.status) + ")");
    }
    if (factor_->minor < static_cast<size_t>(n)) {
      return StatusAt(StatusCode::kFailed, field,
                      "M = J'W_e J + W_ff + W_dff is not positive definite (column " +
                          std::to_string(factor_->minor) + ")");
    }
    return {};
  }

  // M x with the factorised M (upper triangle stored).
  Eigen::VectorXd Multiply(const Eigen::VectorXd& x) const {
    const int* start = static_cast<const int*>(matrix_->p);
    const int* row = static_cast<const int*>(matrix_->i);
    const double* value = static_cast<const double*>(matrix_->x);
    Eigen::VectorXd y = Eigen::VectorXd::Zero(x.size());
    for (Eigen::Index q = 0; q < x.size(); ++q) {
      for (int at = start[q]; at < start[q + 1]; ++at) {
        const int p = row[at];
        y[p] += value[at] * x[q];
        if (p != q) y[q] += value[at] * x[p];
      }
    }
    return y;
  }
  // The stored entries M(p, q), p <= q, column by column: (row p, column q, value).
  const cholmod_sparse& matrix() const { return *matrix_; }

  Eigen::VectorXd Solve(const Eigen::VectorXd& rhs) {
    cholmod_dense b;
    b.nrow = static_cast<size_t>(rhs.size());
    b.ncol = 1;
    b.nzmax = b.nrow;
    b.d = b.nrow;
    b.x = const_cast<double*>(rhs.data());
    b.z = nullptr;
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    cholmod_dense* x = cholmod_solve(CHOLMOD_A, factor_, &b, &common_);
    Eigen::VectorXd out = Eigen::Map<const Eigen::VectorXd>(static_cast<double*>(x->x), rhs.size());
    cholmod_free_dense(&x, &common_);
    return out;
  }

 private:
  cholmod_common common_;
  cholmod_factor* factor_ = nullptr;
  cholmod_sparse* matrix_ = nullptr;
};

// min 1/2 f'M f - r'f subject to |f[k]| <= u_max, by Ipopt in x = f / u_max with the objective
// scaled to O(1); the Hessian is M's band (lower triangle).
Eigen::VectorXd SolveBoxQp(const BandedCholesky& m, const Eigen::VectorXd& r, double u_max,
                           const Eigen::VectorXd& start, const nlp::Options& options,
                           nlp::Summary* summary) {
  const cholmod_sparse& a = m.matrix();
  const Eigen::Index n = r.size();
  const int* col = static_cast<const int*>(a.p);
  const int* row = static_cast<const int*>(a.i);
  const double* value = static_cast<const double*>(a.x);
  double diagonal_sum = 0.0;
  for (Eigen::Index q = 0; q < n; ++q) diagonal_sum += value[col[q + 1] - 1];  // rows ascending
  const double scale = 1.0 / (u_max * u_max * diagonal_sum / n);
  nlp::Problem problem;
  problem.num_variables = static_cast<int>(n);
  problem.variable_lower = -Eigen::VectorXd::Ones(n);
  problem.variable_upper = Eigen::VectorXd::Ones(n);
  problem.objective = [&](const Eigen::VectorXd& x, double* f) {
    *f = scale * (0.5 * u_max * u_max * x.dot(m.Multiply(x)) - u_max * r.dot(x));
    return true;
  };
  problem.gradient = [&](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
    g = scale * (u_max * u_max * m.Multiply(x) - u_max * r);
    return true;
  };
  for (Eigen::Index q = 0; q < n; ++q) {
    for (int at = col[q]; at < col[q + 1]; ++at)
      problem.hessian_pattern.Add(static_cast<int>(q), row[at]);
  }
  problem.sparse_hessian = [&](const Eigen::VectorXd&, double sigma, const Eigen::VectorXd&,
                               Eigen::Ref<Eigen::VectorXd> values) {
    const double factor = sigma * scale * u_max * u_max;
    for (int e = 0; e < problem.hessian_pattern.size(); ++e) values[e] = factor * value[e];
    return true;
  };
  nlp::Options o = options;
  o.adaptive_barrier = true;  // convex
  nlp::Solution solution;
  nlp::Solve(o, problem, (start / u_max).cwiseMax(-1.0).cwiseMin(1.0), &solution, summary);
  return u_max * solution.x;
}

}  // namespace

StatusOr<LiftedUpdate> UpdateLifted(const std::vector<ProcessSensitivity>& model,
                                    const Weights& weights, const Eigen::MatrixXd& feedforward_j,
                                    const Eigen::MatrixXd& error_j, double band_tolerance,
                                    const LiftedOptions& options) {
  const Eigen::Index samples = error_j.cols();
  LiftedUpdate update;
  update.feedforward.resize(feedforward_j.rows(), samples);
  update.predicted_error = error_j;
  // SG's Markov parameters per axis and one bandwidth for all (one symbolic analysis).
  std::vector<Eigen::VectorXd> impulse;
  Eigen::Index band = 0;
  for (size_t axis = 0; axis < model.size(); ++axis) {
    const std::string field = "model.axes[" + std::to_string(axis) + "]";
    const Eigen::Index i = static_cast<Eigen::Index>(axis);
    if (!(weights.feedforward[i] + weights.feedforward_change[i] > 0.0)) {
      return InvalidArgument("weights",
                             "W_ff + W_dff is 0 on input " + std::to_string(axis) +
                                 ": lifted ILC needs it > 0 (the last input sample reaches no "
                                 "error sample, so J'J is singular)");
    }
    impulse.push_back(model[axis].ImpulseResponse(samples));
    const Eigen::VectorXd& h = impulse.back();
    const double peak = h.cwiseAbs().maxCoeff();
    Eigen::Index axis_band = 0;
    for (Eigen::Index k = samples - 1; k >= 0; --k) {
      if (std::abs(h[k]) > band_tolerance * peak) {
        axis_band = k;
        break;
      }
    }
    if (axis_band > kMaxLiftedBandwidth) {
      return StatusAt(StatusCode::kFailed, field,
                      "SG's impulse response stays above " + std::to_string(band_tolerance) +
                          " of its peak for " + std::to_string(axis_band) + " samples (limit " +
                          std::to_string(kMaxLiftedBandwidth) +
                          "): the lifted matrices are not banded; add feedback or raise "
                          "band_tolerance");
    }
    update.bandwidth.push_back(static_cast<int>(axis_band));
    band = std::max(band, axis_band);
  }
  BandedCholesky cholesky;
  for (size_t axis = 0; axis < model.size(); ++axis) {
    const std::string field = "model.axes[" + std::to_string(axis) + "]";
    const Eigen::Index i = static_cast<Eigen::Index>(axis);
    const double w_e = weights.error[i], w_ff = weights.feedforward[i];
    const double w_dff = weights.feedforward_change[i];
    const ProcessSensitivity& sg = model[axis];
    const Eigen::VectorXd& h_full = impulse[axis];
    if (Status s = cholesky.Factorize(h_full, static_cast<int>(band), w_e, w_ff + w_dff, field);
        !s.ok()) {
      return s;
    }
    const Eigen::VectorXd f_j = feedforward_j.row(i).transpose();
    const Eigen::VectorXd e_j = error_j.row(i).transpose();
    // (J'W_e J + W_dff) f_j + J'W_e e_j = w_e J'(J f_j + e_j) + w_dff f_j.
    const Eigen::VectorXd rhs = w_e * sg.ApplyTranspose(sg.Apply(f_j) + e_j) + w_dff * f_j;
    Eigen::VectorXd f_next = cholesky.Solve(rhs);
    if (options.max_abs_input.size() > 0 &&
        f_next.cwiseAbs().maxCoeff() > options.max_abs_input[i]) {
      // The unconstrained optimum breaks the limit: the box-constrained QP (convex).
      nlp::Summary summary;
      const Eigen::VectorXd x =
          SolveBoxQp(cholesky, rhs, options.max_abs_input[i], f_next, options.solver, &summary);
      update.constrained = true;
      if (update.summary.IsSolutionUsable() || update.summary.iterations == 0)
        update.summary = summary;
      if (x.size() == samples) f_next = x;
    }
    update.feedforward.row(i) = f_next.transpose();
    update.predicted_error.row(i) -= sg.Apply(f_next - f_j).transpose();
    if (w_dff > 0.0) {
      double lambda_min = 0.0;  // of M
      if (h_full[0] == 0.0) {
        // A strictly proper SG (h[0] = 0): the last column of J is zero, so J'J is singular and
        // lambda_min(M) = W_ff + W_dff exactly.
        lambda_min = w_ff + w_dff;
      } else {
        // lambda_max(M^-1) by power iteration with the factor (M symmetric positive definite).
        Eigen::VectorXd v = Eigen::VectorXd::Ones(samples).normalized();
        double lambda = 0.0;
        for (int it = 0; it < 100; ++it) {
          const Eigen::VectorXd w = cholesky.Solve(v);
          const double next = v.dot(w);
          v = w.normalized();
          const bool settled = std::abs(next - lambda) <= 1e-9 * next;
          lambda = next;
          if (settled) break;
        }
        lambda_min = 1.0 / lambda;
      }
      update.convergence_value = std::max(update.convergence_value, w_dff / lambda_min);
    }
  }
  return update;
}

}  // namespace servotune::ilc
