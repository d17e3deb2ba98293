#include "lifted_update.h"

#include <cholmod.h>

#include <cmath>
#include <memory>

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
    if (m == nullptr) return {StatusCode::kInternal, "CHOLMOD could not allocate M", field};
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
    cholmod_free_sparse(&m, &common_);
    if (!analysed || common_.status < CHOLMOD_OK) {
      return {StatusCode::kFailed, "CHOLMOD failed (status " + std::to_string(common_.status) + ")",
              field};
    }
    if (factor_->minor < static_cast<size_t>(n)) {
      return {StatusCode::kFailed,
              "M = J'W_e J + W_ff + W_dff is not positive definite (column " +
                  std::to_string(factor_->minor) + ")",
              field};
    }
    return {};
  }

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
};

}  // namespace

StatusOr<LiftedUpdate> UpdateLifted(const std::vector<ProcessSensitivity>& model,
                                    const Weights& weights, const Eigen::MatrixXd& feedforward_j,
                                    const Eigen::MatrixXd& error_j, double band_tolerance) {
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
      return Status(StatusCode::kFailed,
                    "SG's impulse response stays above " + std::to_string(band_tolerance) +
                        " of its peak for " + std::to_string(axis_band) + " samples (limit " +
                        std::to_string(kMaxLiftedBandwidth) +
                        "): the lifted matrices are not banded; add feedback or raise "
                        "band_tolerance",
                    field);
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
    const Eigen::VectorXd f_next = cholesky.Solve(rhs);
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
