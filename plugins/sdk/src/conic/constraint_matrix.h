// The constraint space of the native interior-point method (native_ipm.cc) and the rows of G:
// the stacked constraint matrix of G x + s = h read from the problem's blocks in chunks, and the
// layout of every vector of the constraint space. Internal to the sdk.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <vector>

#include "servotune/sdk/conic/problem.h"

namespace servotune::conic::internal {

// The Eigen types every file of the native method uses.
using Eigen::ArrayXd;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// One slice of the stacked constraint matrix G, and of every vector of the constraint space: a run
// of rows of one linear block, or a run of cones of one cone block. Vectors of the constraint space
// are stored flat, chunk after chunk (linear chunks first). A cone chunk of c cones holds its c
// t-entries, then its c real parts, then its c imaginary parts, so the rows of a chunk are one
// contiguous segment and each component is a contiguous array (vectorised per-cone maths without
// gathers).
struct Chunk {
  const LinearBlock* linear = nullptr;  // exactly one of linear / cone is set
  const ConeBlock* cone = nullptr;
  bool has_g = true;  // cone chunks: g is not identically zero
  int block_row = 0;  // first row (cone) of the chunk inside its block
  int size = 0;       // rows (linear) or cones
  int offset = 0;     // first entry in a flat constraint-space vector
  int first = 0;      // first cone in the global cone numbering (cone chunks)
  int rows() const { return linear != nullptr ? size : 3 * size; }
};

// G and h of G x + s = h, read from the problem's blocks in chunks.
class ConstraintMatrix {
 public:
  ConstraintMatrix(const Problem& problem, int chunk_cones) : n_(problem.num_variables()) {
    for (const LinearBlock& block : problem.linear_blocks()) {
      for (int row = 0; row < block.size(); row += 3 * chunk_cones) {
        Chunk chunk;
        chunk.linear = &block;
        chunk.block_row = row;
        chunk.size = std::min(3 * chunk_cones, block.size() - row);
        chunk.offset = num_rows_;
        chunk.first = num_linear_;
        num_rows_ += chunk.size;
        num_linear_ += chunk.size;
        max_rows_ = std::max(max_rows_, chunk.rows());
        chunks_.push_back(chunk);
      }
    }
    for (const ConeBlock& block : problem.cone_blocks()) {
      const bool has_g = block.g.size() > 0 && block.g.cwiseAbs().maxCoeff() > 0.0;
      for (int row = 0; row < block.size(); row += chunk_cones) {
        Chunk chunk;
        chunk.cone = &block;
        chunk.has_g = has_g;
        chunk.block_row = row;
        chunk.size = std::min(chunk_cones, block.size() - row);
        chunk.offset = num_rows_;
        chunk.first = num_cones_;
        num_rows_ += chunk.rows();
        num_cones_ += chunk.size;
        max_rows_ = std::max(max_rows_, chunk.rows());
        chunks_.push_back(chunk);
      }
    }
    buffer_.resize(max_rows_, n_);
    h_.resize(num_rows_);
    identity_.setZero(num_rows_);
    for (const Chunk& chunk : chunks_) {
      if (chunk.linear != nullptr) {
        h_.segment(chunk.offset, chunk.size) = chunk.linear->h.segment(chunk.block_row, chunk.size);
        identity_.segment(chunk.offset, chunk.size).setOnes();
      } else {
        const int c = chunk.size;
        h_.segment(chunk.offset, c) = chunk.cone->b.segment(chunk.block_row, c);
        h_.segment(chunk.offset + c, c) = chunk.cone->a.segment(chunk.block_row, c).real();
        h_.segment(chunk.offset + 2 * c, c) = chunk.cone->a.segment(chunk.block_row, c).imag();
        identity_.segment(chunk.offset, c).setOnes();
      }
    }
  }

  int num_variables() const { return n_; }
  int num_rows() const { return num_rows_; }  // m_l + 3 m_c
  int num_linear() const { return num_linear_; }
  int num_cones() const { return num_cones_; }
  int max_chunk_rows() const { return max_rows_; }
  const std::vector<Chunk>& chunks() const { return chunks_; }
  const Eigen::VectorXd& h() const { return h_; }
  // e, the identity of the Jordan algebra of K: 1 on linear rows and on the t entry of each cone.
  const Eigen::VectorXd& identity() const { return identity_; }

  // The rows of G belonging to chunk (chunk.rows() x n): a view of the real copy of G when it is
  // kept (see KeepCopy), else written into a workspace owned by this object, valid until the next
  // call.
  Eigen::Block<Eigen::MatrixXd> Rows(const Chunk& chunk) {
    if (copy_.rows() > 0) return copy_.middleRows(chunk.offset, chunk.rows());
    return Fill(chunk);
  }

  // Keeps a real copy of G in chunk order when it has at most max_entries entries: each iteration
  // reads G several times, and converting the complex blocks costs as much as the arithmetic.
  void KeepCopy(double max_entries) {
    if (static_cast<double>(num_rows_) * n_ > max_entries) return;
    Eigen::MatrixXd copy(num_rows_, n_);
    for (const Chunk& chunk : chunks_) copy.middleRows(chunk.offset, chunk.rows()) = Fill(chunk);
    copy_.swap(copy);
  }

 private:
  Eigen::Block<Eigen::MatrixXd> Fill(const Chunk& chunk) {
    Eigen::Block<Eigen::MatrixXd> rows = buffer_.topRows(chunk.rows());
    if (chunk.linear != nullptr) {
      rows = chunk.linear->G.middleRows(chunk.block_row, chunk.size);
      return rows;
    }
    const int c = chunk.size;
    const ConeBlock& block = *chunk.cone;
    if (chunk.has_g) {
      rows.topRows(c) = -block.g.middleRows(chunk.block_row, c);
    } else {
      rows.topRows(c).setZero();
    }
    rows.middleRows(c, c) = -block.A.middleRows(chunk.block_row, c).real();
    rows.bottomRows(c) = -block.A.middleRows(chunk.block_row, c).imag();
    return rows;
  }

  int n_;
  int num_rows_ = 0;
  int num_linear_ = 0;
  int num_cones_ = 0;
  int max_rows_ = 0;
  std::vector<Chunk> chunks_;
  Eigen::MatrixXd buffer_;
  Eigen::MatrixXd copy_;  // G in chunk order, when kept
  Eigen::VectorXd h_;
  Eigen::VectorXd identity_;
};

// The three components (t, Re, Im) of the cones of one chunk in a flat vector, as arrays.
template <typename Vector>
auto Component(Vector&& u, const Chunk& chunk, int k) {
  return u.segment(chunk.offset + k * chunk.size, chunk.size).array();
}

}  // namespace servotune::conic::internal
