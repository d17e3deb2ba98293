// The normal equations of the native interior-point method (native_ipm.cc): S dx = r with
// S = G' W^-2 G = V'V, V = W^-1 G, accumulated chunk by chunk (constraint_matrix.h), as a dense
// Eigen LLT or a sparse CHOLMOD factorisation. Internal to the sdk.
#pragma once

#include <Eigen/Dense>
#include <memory>

#include "conic/constraint_matrix.h"

namespace servotune::conic::internal {

class NormalEquations {
 public:
  virtual ~NormalEquations() = default;
  virtual const char* name() const = 0;
  virtual void Reset() = 0;                                                              // S = 0
  virtual void Add(const Chunk& chunk, const Eigen::Ref<const Eigen::MatrixXd>& v) = 0;  // S += V'V
  // Factors the regularised S; false if it fails even with a larger regularisation.
  virtual bool Factor() = 0;
  virtual void Solve(Eigen::MatrixXd* rhs) = 0;  // in place, S_reg^-1 rhs
};

// Dense n x n Schur complement with Eigen (one SYRK per chunk).
std::unique_ptr<NormalEquations> MakeDenseNormalEquations(int n);
// Sparse normal equations with CHOLMOD on the pattern of G; nullptr if CHOLMOD fails to set up.
std::unique_ptr<NormalEquations> MakeCholmodNormalEquations(ConstraintMatrix* G);

}  // namespace servotune::conic::internal
