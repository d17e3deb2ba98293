// The normal equations of the native interior-point method (normal_equations.h).
#include "conic/normal_equations.h"

#include <cholmod.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace servotune::conic::internal {
namespace {

constexpr double kRegularisation = 1e-13;  // relative to the (Jacobi-scaled) unit diagonal

// Dense n x n Schur complement with Eigen: one symmetric rank-k update (SYRK) per chunk, LLT of the
// Jacobi-scaled matrix D S D + delta I, D = diag(S)^-1/2 (so the regularisation is relative to each
// variable's own scale and the factorisation does not care how the columns of G are scaled).
class DenseNormalEquations final : public NormalEquations {
 public:
  explicit DenseNormalEquations(int n) : s_(n, n), scaled_(n, n), jacobi_(n), llt_(n) {}
  const char* name() const override { return "dense LLT"; }
  void Reset() override { s_.setZero(); }
  void Add(const Chunk&, const Eigen::Ref<const MatrixXd>& v) override {
    s_.selfadjointView<Eigen::Lower>().rankUpdate(v.transpose());
  }
  bool Factor() override {
    const Index n = s_.rows();
    for (Index i = 0; i < n; ++i) {
      jacobi_[i] = s_(i, i) > 0.0 ? 1.0 / std::sqrt(s_(i, i)) : 1.0;
    }
    for (double delta = kRegularisation; delta < 1e-3; delta *= 100.0) {
      scaled_.triangularView<Eigen::Lower>() =
          (jacobi_.asDiagonal() * s_ * jacobi_.asDiagonal()).triangularView<Eigen::Lower>();
      scaled_.diagonal().array() += delta;
      llt_.compute(scaled_);
      if (llt_.info() == Eigen::Success) return true;
    }
    return false;
  }
  void Solve(MatrixXd* rhs) override {
    *rhs = jacobi_.asDiagonal() * *rhs;
    llt_.solveInPlace(*rhs);
    *rhs = jacobi_.asDiagonal() * *rhs;
  }

 private:
  MatrixXd s_;       // lower triangle of S
  MatrixXd scaled_;  // lower triangle of D S D + delta I
  VectorXd jacobi_;  // D
  Eigen::LLT<MatrixXd> llt_;
};

// Sparse normal equations with CHOLMOD: A = V' (n x rows of G, one column per row of G) with a
// fixed pattern (per cone the union of the patterns of its three rows of G, since W^-1 mixes them),
// analysed once; each iteration refills the values and factors A A' + beta I.
class CholmodNormalEquations final : public NormalEquations {
 public:
  // Builds the pattern of V' from a pass over G. Construction fails (ok() false) if CHOLMOD does.
  explicit CholmodNormalEquations(ConstraintMatrix* G) : n_(G->num_variables()) {
    cholmod_start(&common_);
    common_.print = 0;
    std::vector<int> column_start(G->num_rows() + 1, 0);
    std::vector<int> row_index;
    std::vector<int> pattern;
    // The variables of row j of a linear chunk, or of any of the three rows of cone j.
    const auto RowPattern = [this](const auto& rows, const Chunk& chunk, int j,
                                   std::vector<int>* out) {
      const int per = chunk.linear != nullptr ? 1 : 3;
      out->clear();
      for (int i = 0; i < n_; ++i) {
        bool nonzero = false;
        for (int k = 0; k < per; ++k) nonzero |= rows(j + k * chunk.size, i) != 0.0;
        if (nonzero) out->push_back(i);
      }
    };
    for (const Chunk& chunk : G->chunks()) {
      const auto rows = G->Rows(chunk);
      const int per = chunk.linear != nullptr ? 1 : 3;
      for (int j = 0; j < chunk.size; ++j) {
        RowPattern(rows, chunk, j, &pattern);
        for (int k = 0; k < per; ++k) {
          column_start[chunk.offset + j + k * chunk.size + 1] = static_cast<int>(pattern.size());
        }
      }
    }
    for (size_t k = 1; k < column_start.size(); ++k) column_start[k] += column_start[k - 1];
    // Second pass: the row indices, column by column.
    row_index.assign(column_start.back(), 0);
    for (const Chunk& chunk : G->chunks()) {
      const auto rows = G->Rows(chunk);
      const int per = chunk.linear != nullptr ? 1 : 3;
      for (int j = 0; j < chunk.size; ++j) {
        RowPattern(rows, chunk, j, &pattern);
        for (int k = 0; k < per; ++k) {
          const int column = chunk.offset + j + k * chunk.size;
          std::copy(pattern.begin(), pattern.end(), row_index.begin() + column_start[column]);
        }
      }
    }
    a_ = cholmod_allocate_sparse(n_, G->num_rows(), column_start.back(), /*sorted=*/1,
                                 /*packed=*/1, /*stype=*/0, CHOLMOD_REAL, &common_);
    if (a_ == nullptr) return;
    std::copy(column_start.begin(), column_start.end(), static_cast<int*>(a_->p));
    std::copy(row_index.begin(), row_index.end(), static_cast<int*>(a_->i));
    std::fill_n(static_cast<double*>(a_->x), column_start.back(), 1.0);
    factor_ = cholmod_analyze(a_, &common_);
  }
  ~CholmodNormalEquations() override {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    if (a_ != nullptr) cholmod_free_sparse(&a_, &common_);
    cholmod_finish(&common_);
  }
  bool ok() const { return factor_ != nullptr; }
  const char* name() const override { return "CHOLMOD"; }
  void Reset() override {}
  void Add(const Chunk& chunk, const Eigen::Ref<const MatrixXd>& v) override {
    const int* p = static_cast<const int*>(a_->p);
    const int* i = static_cast<const int*>(a_->i);
    double* x = static_cast<double*>(a_->x);
    for (int r = 0; r < chunk.rows(); ++r) {
      const int column = chunk.offset + r;
      for (int k = p[column]; k < p[column + 1]; ++k) x[k] = v(r, i[k]);
    }
  }
  bool Factor() override {
    // beta relative to the largest diagonal entry of A A'.
    VectorXd diagonal = VectorXd::Zero(n_);
    const int* p = static_cast<const int*>(a_->p);
    const int* i = static_cast<const int*>(a_->i);
    const double* x = static_cast<const double*>(a_->x);
    for (size_t column = 0; column < a_->ncol; ++column) {
      for (int k = p[column]; k < p[column + 1]; ++k) diagonal[i[k]] += x[k] * x[k];
    }
    const double scale = std::max(diagonal.maxCoeff(), 1e-300);
    for (double delta = kRegularisation; delta < 1e-3; delta *= 100.0) {
      double beta[2] = {delta * scale, 0.0};
      if (cholmod_factorize_p(a_, beta, nullptr, 0, factor_, &common_) &&
          common_.status == CHOLMOD_OK) {
        return true;
      }
    }
    return false;
  }
  void Solve(MatrixXd* rhs) override {
    cholmod_dense b;
    b.nrow = rhs->rows();
    b.ncol = rhs->cols();
    b.nzmax = rhs->size();
    b.d = rhs->rows();
    b.x = rhs->data();
    b.z = nullptr;
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    cholmod_dense* solution = cholmod_solve(CHOLMOD_A, factor_, &b, &common_);
    if (solution == nullptr) {
      rhs->setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    *rhs = Eigen::Map<const MatrixXd>(static_cast<const double*>(solution->x), rhs->rows(),
                                      rhs->cols());
    cholmod_free_dense(&solution, &common_);
  }

 private:
  int n_;
  cholmod_common common_;
  cholmod_sparse* a_ = nullptr;
  cholmod_factor* factor_ = nullptr;
};

}  // namespace

std::unique_ptr<NormalEquations> MakeDenseNormalEquations(int n) {
  return std::make_unique<DenseNormalEquations>(n);
}

std::unique_ptr<NormalEquations> MakeCholmodNormalEquations(ConstraintMatrix* G) {
  auto sparse = std::make_unique<CholmodNormalEquations>(G);
  if (!sparse->ok()) return nullptr;
  return sparse;
}

}  // namespace servotune::conic::internal
