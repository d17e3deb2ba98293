// The native interior-point backend (native_ipm.h).
//
// Problem (the primal) and its dual:
//   minimise c'x  s.t.  G x + s = h,  s in K          maximise -h'z  s.t.  G'z + c = 0,  z in K,
// K = R_+^{m_l} x (Q^3)^{m_c} (self-dual), Q^3 = {(t, u) : t >= |u|}. A modulus cone |a + A x| <= b
// + g'x is the slack s = (b + g'x, Re(a + A x), Im(a + A x)) in Q^3, so its rows of G are (-g', -Re
// A, -Im A) and its entries of h are (b, Re a, Im a).
//
// Method: the homogeneous self-dual embedding of CVXOPT's conelp (Vandenberghe, "The CVXOPT linear
// and quadratic cone program solvers", 2010, section 7) and ECOS (Domahidi, Chu, Boyd, ECC 2013):
//   G'z + c tau = 0,   G x + s - h tau = 0,   c'x + h'z + kappa = 0,   s, z in K,  tau, kappa >= 0,
// solved by Mehrotra's predictor-corrector with Nesterov-Todd scaling. The iterates stay bounded;
// when tau -> 0 the limit is a certificate of primal infeasibility (h'z < 0) or of dual
// infeasibility (c'x < 0), which is how infeasible and unbounded problems are recognised, not by an
// iteration limit.
//
// Linear algebra: every Newton system reduces to the normal equations (G' W^-2 G) dx = r. With few
// variables (n) and many cones (m) the n x n Schur complement is formed as a sum of per-cone rank-3
// terms, (W^-1 G)'(W^-1 G), one symmetric rank update (SYRK) per chunk of cones; G is processed
// chunk by chunk (a real copy in chunk order is kept up to kMaxCopiedEntries, else the rows are
// converted from the problem's complex blocks on the fly), so each pass touches a chunk of G while
// it is in cache. Dense Eigen LLT when n is small; CHOLMOD (of A A' with A = (W^-1 G)') when n is
// large and G is sparse.
//
// Accuracy near the solution (W^-2 grows like 1/mu there): the slack step ds comes from the primal
// equation, not from W^2 dz; right-hand sides s + (small) are split so that W^-2 s = z is used
// exactly; and refinement works on corrections (see CompleteSolve). With these the default 1e-9
// tolerances are reached; without them the residuals stalled near 1e-7.
//
// Free variables: every x is free, and G may be rank deficient (a variable that no constraint
// touches, or dependent columns), which makes G' W^-2 G singular. As ECOS does for its KKT system
// we factor a slightly regularised matrix (Jacobi-scaled S + delta I, delta = 1e-13) and recover
// the solution of the unregularised system by iterative refinement, whose residual r - G'W^-2 G dx
// is computed from G itself (not from the formed S), so refinement also removes the rounding error
// of forming S. A column of G that is exactly zero with c_i != 0 is an unbounded direction and is
// reported as such before any iteration.
#include "conic/native_ipm.h"

#include <cholmod.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace servotune::conic::internal {
namespace {

using Eigen::ArrayXd;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// ---------------------------------------------------------------------------------------------------
// The constraint space and the rows of G.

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
  const VectorXd& h() const { return h_; }
  // e, the identity of the Jordan algebra of K: 1 on linear rows and on the t entry of each cone.
  const VectorXd& identity() const { return identity_; }

  // The rows of G belonging to chunk (chunk.rows() x n): a view of the real copy of G when it is
  // kept (see KeepCopy), else written into a workspace owned by this object, valid until the next
  // call.
  Eigen::Block<MatrixXd> Rows(const Chunk& chunk) {
    if (copy_.rows() > 0) return copy_.middleRows(chunk.offset, chunk.rows());
    return Fill(chunk);
  }

  // Keeps a real copy of G in chunk order when it has at most max_entries entries: each iteration
  // reads G several times, and converting the complex blocks costs as much as the arithmetic.
  void KeepCopy(double max_entries) {
    if (static_cast<double>(num_rows_) * n_ > max_entries) return;
    MatrixXd copy(num_rows_, n_);
    for (const Chunk& chunk : chunks_) copy.middleRows(chunk.offset, chunk.rows()) = Fill(chunk);
    copy_.swap(copy);
  }

 private:
  Eigen::Block<MatrixXd> Fill(const Chunk& chunk) {
    Eigen::Block<MatrixXd> rows = buffer_.topRows(chunk.rows());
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
  MatrixXd buffer_;
  MatrixXd copy_;  // G in chunk order, when kept
  VectorXd h_;
  VectorXd identity_;
};

// The three components (t, Re, Im) of the cones of one chunk in a flat vector, as arrays.
template <typename Vector>
auto Component(Vector&& u, const Chunk& chunk, int k) {
  return u.segment(chunk.offset + k * chunk.size, chunk.size).array();
}

// ---------------------------------------------------------------------------------------------------
// Nesterov-Todd scaling and the Jordan algebra of K.

// The NT scaling W of the pair (s, z), W z = W^-1 s = lambda:
//   linear rows:  W = diag(d), d = sqrt(s / z);
//   Q^3 cones:    W = eta Wbar, Wbar = [w0, w1'; w1, I + w1 w1' / (1 + w0)] (symmetric,
//   J-orthogonal,
//                 Wbar^2 = 2 wbar wbar' - J, Wbar^-1 = J Wbar J), J = diag(1, -1, -1),
//                 eta = (s'Js / z'Jz)^(1/4), wbar = (sbar + J zbar) / (2 gamma),
//                 sbar = s / sqrt(s'Js), zbar = z / sqrt(z'Jz), gamma = sqrt((1 + sbar'zbar) / 2).
// (Vandenberghe 2010, section 4; ECOS section 4.) One entry per row / cone, vectorised over cones.
struct NtScaling {
  ArrayXd d;                                 // linear rows
  ArrayXd eta, w0, w1, w2, inv_one_plus_w0;  // cones
  VectorXd lambda;                           // flat: W z
  ArrayXd lambda_norm;                       // cones: sqrt(lambda' J lambda) = (s'Js z'Jz)^(1/4)

  void Resize(int num_linear, int num_cones, int num_rows) {
    d.resize(num_linear);
    for (ArrayXd* a : {&eta, &w0, &w1, &w2, &inv_one_plus_w0, &lambda_norm}) a->resize(num_cones);
    lambda.resize(num_rows);
  }
};

// sqrt(u'Ju) = sqrt((u0 - |u1|)(u0 + |u1|)) for the cones of a chunk; the factored form keeps the
// relative accuracy when u is close to the boundary of the cone.
template <typename U0, typename U1, typename U2>
auto ConeNorm(const U0& u0, const U1& u1, const U2& u2) {
  return ((u0 - (u1.square() + u2.square()).sqrt()) * (u0 + (u1.square() + u2.square()).sqrt()))
      .sqrt();
}

// Computes the scaling of (s, z); false if a point is not strictly inside K.
bool ComputeScaling(const ConstraintMatrix& G, const VectorXd& s, const VectorXd& z, NtScaling* w) {
  const int ml = G.num_linear();
  const auto sl = s.head(ml).array();
  const auto zl = z.head(ml).array();
  if (ml > 0 && !((sl > 0.0).all() && (zl > 0.0).all())) return false;
  w->d = (sl / zl).sqrt();
  w->lambda.head(ml) = (sl * zl).sqrt();
  for (const Chunk& chunk : G.chunks()) {
    if (chunk.cone == nullptr) continue;
    const int c = chunk.size, f = chunk.first;
    const auto s0 = Component(s, chunk, 0), s1 = Component(s, chunk, 1),
               s2 = Component(s, chunk, 2);
    const auto z0 = Component(z, chunk, 0), z1 = Component(z, chunk, 1),
               z2 = Component(z, chunk, 2);
    // Temporaries live in the output arrays: eta <- sqrt(s'Js), lambda_norm <- sqrt(z'Jz).
    auto sn = w->eta.segment(f, c);
    auto zn = w->lambda_norm.segment(f, c);
    sn = ConeNorm(s0, s1, s2);
    zn = ConeNorm(z0, z1, z2);
    if (!((sn > 0.0).all() && (zn > 0.0).all() && (s0 > 0.0).all() && (z0 > 0.0).all())) {
      return false;
    }
    auto w0 = w->w0.segment(f, c), w1 = w->w1.segment(f, c), w2 = w->w2.segment(f, c);
    auto inv = w->inv_one_plus_w0.segment(f, c);
    // inv <- 1 / (2 gamma) for now.
    inv = 1.0 / (2.0 * (0.5 * (1.0 + (s0 * z0 + s1 * z1 + s2 * z2) / (sn * zn))).sqrt());
    w0 = (s0 / sn + z0 / zn) * inv;
    w1 = (s1 / sn - z1 / zn) * inv;
    w2 = (s2 / sn - z2 / zn) * inv;
    inv = 1.0 / (1.0 + w0);
    // eta = sqrt(sn / zn); lambda_norm = sqrt(sn zn) = eta zn.
    sn = (sn / zn).sqrt();
    zn = sn * zn;
    // lambda = eta Wbar z.
    auto l0 = Component(w->lambda, chunk, 0), l1 = Component(w->lambda, chunk, 1),
         l2 = Component(w->lambda, chunk, 2);
    const auto& eta = sn;
    l0 = eta * (w0 * z0 + w1 * z1 + w2 * z2);
    l1 = eta * (z1 + w1 * (z0 + (w1 * z1 + w2 * z2) * inv));
    l2 = eta * (z2 + w2 * (z0 + (w1 * z1 + w2 * z2) * inv));
  }
  return true;
}

enum class ScalingPower { kW, kWInverse, kWSquared, kWInverseSquared };

// out = W^p u for the rows of one chunk; u and out are (rows x k) blocks (components stacked for
// cone chunks) and must not alias.
template <typename In, typename Out>
void ScaleChunk(const NtScaling& w, const Chunk& chunk, ScalingPower power, const In& u,
                Out&& out) {
  if (chunk.linear != nullptr) {
    const auto d = w.d.segment(chunk.first, chunk.size);
    switch (power) {
      case ScalingPower::kW:
        out.array() = u.array().colwise() * d;
        break;
      case ScalingPower::kWInverse:
        out.array() = u.array().colwise() / d;
        break;
      case ScalingPower::kWSquared:
        out.array() = u.array().colwise() * d.square();
        break;
      case ScalingPower::kWInverseSquared:
        out.array() = u.array().colwise() / d.square();
        break;
    }
    return;
  }
  const int c = chunk.size, f = chunk.first;
  const auto eta = w.eta.segment(f, c);
  const auto w0 = w.w0.segment(f, c), w1 = w.w1.segment(f, c), w2 = w.w2.segment(f, c);
  const auto inv = w.inv_one_plus_w0.segment(f, c);
  for (Index j = 0; j < u.cols(); ++j) {
    const auto u0 = u.col(j).segment(0, c).array();
    const auto u1 = u.col(j).segment(c, c).array();
    const auto u2 = u.col(j).segment(2 * c, c).array();
    auto o0 = out.col(j).segment(0, c).array();
    auto o1 = out.col(j).segment(c, c).array();
    auto o2 = out.col(j).segment(2 * c, c).array();
    switch (power) {
      case ScalingPower::kW:  // eta [w0 u0 + w1'u1; u1 + w1 (u0 + w1'u1 / (1 + w0))]
        o0 = eta * (w0 * u0 + w1 * u1 + w2 * u2);
        o1 = eta * (u1 + w1 * (u0 + (w1 * u1 + w2 * u2) * inv));
        o2 = eta * (u2 + w2 * (u0 + (w1 * u1 + w2 * u2) * inv));
        break;
      case ScalingPower::kWInverse:  // (1/eta) [w0 u0 - w1'u1; u1 + w1 (w1'u1 / (1 + w0) - u0)]
        o0 = (w0 * u0 - w1 * u1 - w2 * u2) / eta;
        o1 = (u1 + w1 * ((w1 * u1 + w2 * u2) * inv - u0)) / eta;
        o2 = (u2 + w2 * ((w1 * u1 + w2 * u2) * inv - u0)) / eta;
        break;
      case ScalingPower::kWSquared:  // eta^2 (2 wbar (wbar'u) - J u)
        o0 = eta.square() * (2.0 * w0 * (w0 * u0 + w1 * u1 + w2 * u2) - u0);
        o1 = eta.square() * (2.0 * w1 * (w0 * u0 + w1 * u1 + w2 * u2) + u1);
        o2 = eta.square() * (2.0 * w2 * (w0 * u0 + w1 * u1 + w2 * u2) + u2);
        break;
      case ScalingPower::kWInverseSquared:  // eta^-2 (2 J wbar (wbar'J u) - J u)
        o0 = (2.0 * w0 * (w0 * u0 - w1 * u1 - w2 * u2) - u0) / eta.square();
        o1 = (-2.0 * w1 * (w0 * u0 - w1 * u1 - w2 * u2) + u1) / eta.square();
        o2 = (-2.0 * w2 * (w0 * u0 - w1 * u1 - w2 * u2) + u2) / eta.square();
        break;
    }
  }
}

// out = W^p u for a whole flat vector (out != u).
void Scale(const ConstraintMatrix& G, const NtScaling& w, ScalingPower power, const VectorXd& u,
           VectorXd* out) {
  out->resize(u.size());
  for (const Chunk& chunk : G.chunks()) {
    ScaleChunk(w, chunk, power, u.segment(chunk.offset, chunk.rows()),
               out->segment(chunk.offset, chunk.rows()));
  }
}

// out = u o v, the Jordan product: u v on linear rows, (u'v, u0 v1 + v0 u1) on cones.
void JordanProduct(const ConstraintMatrix& G, const VectorXd& u, const VectorXd& v, VectorXd* out) {
  out->resize(u.size());
  const int ml = G.num_linear();
  out->head(ml) = u.head(ml).cwiseProduct(v.head(ml));
  for (const Chunk& chunk : G.chunks()) {
    if (chunk.cone == nullptr) continue;
    const auto u0 = Component(u, chunk, 0), u1 = Component(u, chunk, 1),
               u2 = Component(u, chunk, 2);
    const auto v0 = Component(v, chunk, 0), v1 = Component(v, chunk, 1),
               v2 = Component(v, chunk, 2);
    Component(*out, chunk, 0) = u0 * v0 + u1 * v1 + u2 * v2;
    Component(*out, chunk, 1) = u0 * v1 + v0 * u1;
    Component(*out, chunk, 2) = u0 * v2 + v0 * u2;
  }
}

// out = lambda \ d, the solution u of lambda o u = d: d / lambda on linear rows; on cones
//   u0 = (lambda0 d0 - lambda1'd1) / (lambda'J lambda),  u1 = (d1 - u0 lambda1) / lambda0.
void JordanDivide(const ConstraintMatrix& G, const NtScaling& w, const VectorXd& d, VectorXd* out) {
  out->resize(d.size());
  const int ml = G.num_linear();
  out->head(ml) = d.head(ml).cwiseQuotient(w.lambda.head(ml));
  for (const Chunk& chunk : G.chunks()) {
    if (chunk.cone == nullptr) continue;
    const auto& l = w.lambda;
    const auto l0 = Component(l, chunk, 0), l1 = Component(l, chunk, 1),
               l2 = Component(l, chunk, 2);
    const auto d0 = Component(d, chunk, 0), d1 = Component(d, chunk, 1),
               d2 = Component(d, chunk, 2);
    const auto ln = w.lambda_norm.segment(chunk.first, chunk.size);
    auto u0 = Component(*out, chunk, 0);
    u0 = (l0 * d0 - l1 * d1 - l2 * d2) / ln.square();
    Component(*out, chunk, 1) = (d1 - u0 * l1) / l0;
    Component(*out, chunk, 2) = (d2 - u0 * l2) / l0;
  }
}

// The largest t with lambda + alpha d in K for alpha < 1/t, i.e. the step to the boundary is 1/t
// (t = 0: no boundary). In the scaled space lambda is mapped to a multiple of e by the J-orthogonal
// "boost" H(lambdabar), so on a cone the condition is e + alpha rho in Q^3 with
//   rho0 = lambdabar'J d / ln,  rho1 = d1 / ln - (rho0 + d0 / ln) / (1 + lambdabar0) lambdabar1,
// and t = |rho1| - rho0 (ECOS section 4.3; closed form, no eigenvalue computation).
double InverseStepToBoundary(const ConstraintMatrix& G, const NtScaling& w, const VectorXd& d) {
  const int ml = G.num_linear();
  double t = 0.0;
  if (ml > 0) t = std::max(t, (-d.head(ml).cwiseQuotient(w.lambda.head(ml))).maxCoeff());
  for (const Chunk& chunk : G.chunks()) {
    if (chunk.cone == nullptr) continue;
    // A plain loop: the nested expressions would be re-evaluated term by term as Eigen expressions.
    const int c = chunk.size;
    const double* l = w.lambda.data() + chunk.offset;
    const double* dd = d.data() + chunk.offset;
    const double* ln = w.lambda_norm.data() + chunk.first;
    for (int j = 0; j < c; ++j) {
      const double inv = 1.0 / ln[j];
      const double b0 = l[j] * inv, b1 = l[c + j] * inv, b2 = l[2 * c + j] * inv;
      const double d0 = dd[j] * inv, d1 = dd[c + j] * inv, d2 = dd[2 * c + j] * inv;
      const double rho0 = b0 * d0 - b1 * d1 - b2 * d2;
      const double factor = (rho0 + d0) / (1.0 + b0);
      const double rho1 = d1 - factor * b1, rho2 = d2 - factor * b2;
      t = std::max(t, std::sqrt(rho1 * rho1 + rho2 * rho2) - rho0);
    }
  }
  return t;
}

// min{ t : u + t e in K } (negative when u is inside): -u on linear rows, |u1| - u0 on cones.
double DistanceOutsideCone(const ConstraintMatrix& G, const VectorXd& u) {
  const int ml = G.num_linear();
  double t = -std::numeric_limits<double>::infinity();
  if (ml > 0) t = std::max(t, -u.head(ml).minCoeff());
  for (const Chunk& chunk : G.chunks()) {
    if (chunk.cone == nullptr) continue;
    const auto u0 = Component(u, chunk, 0), u1 = Component(u, chunk, 1),
               u2 = Component(u, chunk, 2);
    t = std::max(t, ((u1.square() + u2.square()).sqrt() - u0).maxCoeff());
  }
  return t;
}

// ---------------------------------------------------------------------------------------------------
// The normal equations S dx = r, S = G' W^-2 G = V'V with V = W^-1 G, accumulated chunk by chunk.

class NormalEquations {
 public:
  virtual ~NormalEquations() = default;
  virtual const char* name() const = 0;
  virtual void Reset() = 0;                                                       // S = 0
  virtual void Add(const Chunk& chunk, const Eigen::Ref<const MatrixXd>& v) = 0;  // S += V'V
  // Factors the regularised S; false if it fails even with a larger regularisation.
  virtual bool Factor() = 0;
  virtual void Solve(MatrixXd* rhs) = 0;  // in place, S_reg^-1 rhs
};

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

// ---------------------------------------------------------------------------------------------------
// The interior-point iteration.

struct Iterate {
  VectorXd x, s, z;
  double tau = 1.0, kappa = 1.0;
};

// Tolerances and constants of the method (CVXOPT conelp values where it has one).
constexpr double kStepFraction = 0.99;  // of the step to the boundary (CVXOPT STEP)
constexpr int kSigmaExponent = 3;       // sigma = (1 - alpha_affine)^3 (CVXOPT EXPON)
constexpr int kMaxRefinementSteps = 4;  // iterative refinement of each normal-equations solve
constexpr double kRefinementTolerance = 1e-14;
constexpr double kMaxCopiedEntries = 6e7;  // a real copy of G up to 480 MB (ConstraintMatrix)

class NativeSolver {
 public:
  NativeSolver(const Options& options, const Problem& problem)
      : options_(options),
        problem_(problem),
        n_(problem.num_variables()),
        G_(problem, ChunkCones(problem.num_variables())),
        c_(problem.objective()) {
    const int rows = G_.num_rows();
    G_.KeepCopy(kMaxCopiedEntries);
    w_.Resize(G_.num_linear(), G_.num_cones(), rows);
    chunk_rows_.resize(G_.max_chunk_rows(), n_);
    chunk_work_.resize(G_.max_chunk_rows(), 4);
    chunk_work2_.resize(G_.max_chunk_rows(), 4);
    gx_.resize(rows);
    rz_.resize(rows);
  }

  void Run(Solution* solution, Summary* summary);

 private:
  // Cones per chunk: about 16k entries of G (128 kB) per chunk, in cache while a pass works on it.
  static int ChunkCones(int n) { return std::clamp(16384 / std::max(n, 1), 32, 4096); }

  bool ChooseNormalEquations();
  bool StartingPoint(Summary* summary, Solution* solution);
  // One pass over G: gx = G x, gtz = G'z, and (if with_schur) S = G'W^-2 G and
  // rhs = G'W^-2 [h, -G x + tau h] (the right-hand sides of the two first Newton systems).
  void ResidualAndSchurPass(bool with_schur);
  // Solves [0 G'; G -W^2] [X; Z] = [R1; R2 + s alpha'] given X = S_reg^-1 (R1 + G'W^-2 (R2 + s
  // alpha')) on entry, by iterative refinement with residuals computed from G. Z and GX are N x k.
  // Right-hand sides of the form R2 + alpha s (the predictor's and the corrector's are s plus small
  // terms) are passed split, because W^-2 s = z exactly: Z = W^-2 (G X - R2) - z alpha'. Evaluating
  // W^-2 (G X - R2 - alpha s) instead would amplify the rounding of that difference by |W^-2|,
  // which grows like 1/mu; this way only the small terms are.
  void CompleteSolve(const MatrixXd& r1, const MatrixXd& r2, const VectorXd& alpha, MatrixXd* x,
                     MatrixXd* z, MatrixXd* gx);
  void MultiplyGt(const MatrixXd& u, MatrixXd* out);  // out = G'u (u: N x k)
  void Finish(Termination termination, const std::string& message, Solution* solution,
              Summary* summary);
  // Ends a run that cannot make progress: returns the best iterate (converged if it meets the
  // tolerances), with `why` in the message.
  void Stall(const std::string& why, Solution* solution, Summary* summary);
  void LogRow(int iteration, double pcost, double dcost, double gap, double pres, double dres,
              double step, double sigma);

  const Options& options_;
  const Problem& problem_;
  const int n_;
  ConstraintMatrix G_;
  const VectorXd& c_;
  std::unique_ptr<NormalEquations> normal_;
  NtScaling w_;
  Iterate it_;
  // The iterate closest to the tolerances so far (by the largest of pres/tol, dres/tol, gap/tol),
  // to fall back to when the iteration stalls at the limit of the arithmetic.
  Iterate best_;
  double best_merit_ = std::numeric_limits<double>::infinity();
  double best_pres_ = 0, best_dres_ = 0, best_gap_ = 0;

  // Per-iteration vectors (sized once).
  VectorXd gx_, rz_, gtz_, rx_;
  MatrixXd schur_rhs_;  // n x 2: G'W^-2 h, G'W^-2 r2 of the predictor
  MatrixXd r2_;         // N x 2: h, -r_z (the predictor's r2 less s, see CompleteSolve)
  // Chunk workspaces.
  MatrixXd chunk_rows_, chunk_work_, chunk_work2_;

  Clock::time_point solve_start_;
  std::string log_;
  double pres_ = 0, dres_ = 0, gap_ = 0;
  int iterations_ = 0;
};

bool NativeSolver::ChooseNormalEquations() {
  if (n_ > options_.dense_schur_max_variables) {
    // Count the nonzeros of G; CHOLMOD only pays off when it is sparse.
    double nonzeros = 0.0;
    for (const Chunk& chunk : G_.chunks()) {
      nonzeros += static_cast<double>((G_.Rows(chunk).array() != 0.0).count());
    }
    const double density = nonzeros / (static_cast<double>(G_.num_rows()) * n_);
    if (density < 0.2) {
      auto sparse = std::make_unique<CholmodNormalEquations>(&G_);
      if (sparse->ok()) {
        normal_ = std::move(sparse);
        return true;
      }
    }
  }
  normal_ = std::make_unique<DenseNormalEquations>(n_);
  return true;
}

void NativeSolver::MultiplyGt(const MatrixXd& u, MatrixXd* out) {
  out->setZero(n_, u.cols());
  for (const Chunk& chunk : G_.chunks()) {
    const auto rows = G_.Rows(chunk);
    out->noalias() += rows.transpose() * u.middleRows(chunk.offset, chunk.rows());
  }
}

bool NativeSolver::StartingPoint(Summary* summary, Solution* solution) {
  // CVXOPT conelp: with W = I,
  //   x0 = argmin |G x - h|  (s0 = h - G x0),   z0 = argmin |z| s.t. G'z + c = 0  (z0 = G S0^-1
  //   (-c)),
  // S0 = G'G; then s0, z0 are shifted along e into the interior of K if needed.
  normal_->Reset();
  MatrixXd rhs = MatrixXd::Zero(n_, 2);
  VectorXd column_norms = VectorXd::Zero(n_);
  for (const Chunk& chunk : G_.chunks()) {
    const auto rows = G_.Rows(chunk);
    normal_->Add(chunk, rows);
    rhs.col(0).noalias() += rows.transpose() * G_.h().segment(chunk.offset, chunk.rows());
    column_norms += rows.colwise().squaredNorm().transpose();
  }
  // A variable no constraint touches: unbounded if it has a cost (the direction -c_i e_i).
  for (int i = 0; i < n_; ++i) {
    if (column_norms[i] == 0.0 && c_[i] != 0.0) {
      solution->certificate_x = VectorXd::Zero(n_);
      solution->certificate_x[i] = -1.0 / c_[i];
      Finish(Termination::kUnbounded,
             "unbounded: variable " + std::to_string(i) +
                 " appears in no constraint and has a nonzero cost",
             solution, summary);
      return false;
    }
  }
  if (!normal_->Factor()) {
    Finish(Termination::kNumericalFailure, "the normal equations G'G could not be factored",
           solution, summary);
    return false;
  }
  rhs.col(1) = -c_;
  normal_->Solve(&rhs);
  MatrixXd gx(G_.num_rows(), 2);
  for (const Chunk& chunk : G_.chunks()) {
    gx.middleRows(chunk.offset, chunk.rows()).noalias() = G_.Rows(chunk) * rhs;
  }
  it_.x = rhs.col(0);
  it_.s = G_.h() - gx.col(0);
  it_.z = gx.col(1);
  const VectorXd& e = G_.identity();
  const double ts = DistanceOutsideCone(G_, it_.s);
  if (ts >= -1e-8 * std::max(it_.s.norm(), 1.0)) it_.s += (1.0 + ts) * e;
  const double tz = DistanceOutsideCone(G_, it_.z);
  if (tz >= -1e-8 * std::max(it_.z.norm(), 1.0)) it_.z += (1.0 + tz) * e;
  it_.tau = 1.0;
  it_.kappa = 1.0;
  return true;
}

void NativeSolver::ResidualAndSchurPass(bool with_schur) {
  gtz_.setZero(n_);
  if (with_schur) {
    normal_->Reset();
    schur_rhs_.setZero(n_, 2);
    r2_.resize(G_.num_rows(), 2);
  }
  for (const Chunk& chunk : G_.chunks()) {
    const int rows = chunk.rows();
    const auto g = G_.Rows(chunk);
    auto gx = gx_.segment(chunk.offset, rows);
    gx.noalias() = g * it_.x;
    gtz_.noalias() += g.transpose() * it_.z.segment(chunk.offset, rows);
    if (!with_schur) continue;
    auto v = chunk_rows_.topRows(rows);
    ScaleChunk(w_, chunk, ScalingPower::kWInverse, g, v);  // V = W^-1 G
    normal_->Add(chunk, v);
    // r2 of the two first systems: h (for (x1, z1)) and, for the affine predictor,
    // -r_z - W (lambda \ (-lambda o lambda)) = -r_z + s, of which only -r_z is kept here (the s
    // part maps to z exactly, see CompleteSolve).
    const auto h = G_.h().segment(chunk.offset, rows);
    auto r2 = r2_.middleRows(chunk.offset, rows);
    r2.col(0) = h;
    r2.col(1) = it_.tau * h - gx - it_.s.segment(chunk.offset, rows);
    auto u = chunk_work_.topRows(rows).leftCols(2);
    ScaleChunk(w_, chunk, ScalingPower::kWInverse, r2, u);
    schur_rhs_.noalias() += v.transpose() * u;  // G'W^-2 r2 = V'(W^-1 r2)
  }
  if (with_schur) schur_rhs_.col(1) += gtz_;  // G'W^-2 s = G'z
}

void NativeSolver::CompleteSolve(const MatrixXd& r1, const MatrixXd& r2, const VectorXd& alpha,
                                 MatrixXd* x, MatrixXd* z, MatrixXd* gx) {
  const Index k = r1.cols();
  z->resize(G_.num_rows(), k);
  gx->resize(G_.num_rows(), k);
  // Z = W^-2 (G X - R2) - z alpha', the second block row solved exactly; the first block row
  // G'Z = R1 is what the (regularised, rounded) normal equations leave a residual in.
  MatrixXd gtz = MatrixXd::Zero(n_, k);
  for (const Chunk& chunk : G_.chunks()) {
    const int rows = chunk.rows();
    const auto g = G_.Rows(chunk);
    gx->middleRows(chunk.offset, rows).noalias() = g * *x;
    auto y = chunk_work_.topRows(rows).leftCols(k);
    y = gx->middleRows(chunk.offset, rows) - r2.middleRows(chunk.offset, rows);
    auto zc = z->middleRows(chunk.offset, rows);
    ScaleChunk(w_, chunk, ScalingPower::kWInverseSquared, y, zc);
    zc.noalias() -= it_.z.segment(chunk.offset, rows) * alpha.transpose();
    gtz.noalias() += g.transpose() * zc;
  }
  MatrixXd residual = r1 - gtz;
  // Iterative refinement as corrections: dX = S^-1 E, X += dX, Z += W^-2 G dX, E -= G'W^-2 G dX.
  // Recomputing Z from scratch would round W^-2 (G X - R2) again, an error of order eps |W^-2|
  // that stops the refinement near the solution; the corrections are small, so their rounding is.
  double error = residual.cwiseAbs().maxCoeff();
  const double scale = std::max(1.0, r1.cwiseAbs().maxCoeff());
  MatrixXd correction(n_, k);
  for (int step = 0; step < kMaxRefinementSteps && error > kRefinementTolerance * scale; ++step) {
    correction = residual;
    normal_->Solve(&correction);
    MatrixXd change = MatrixXd::Zero(n_, k);
    for (const Chunk& chunk : G_.chunks()) {
      const int rows = chunk.rows();
      const auto g = G_.Rows(chunk);
      auto y = chunk_work_.topRows(rows).leftCols(k);
      y.noalias() = g * correction;
      auto dzc = chunk_work2_.topRows(rows).leftCols(k);
      ScaleChunk(w_, chunk, ScalingPower::kWInverseSquared, y, dzc);
      change.noalias() += g.transpose() * dzc;
      gx->middleRows(chunk.offset, rows) += y;
      z->middleRows(chunk.offset, rows) += dzc;
    }
    *x += correction;
    residual -= change;
    const double new_error = residual.cwiseAbs().maxCoeff();
    if (!(new_error < 0.5 * error)) break;  // no longer converging
    error = new_error;
  }
}

void NativeSolver::LogRow(int iteration, double pcost, double dcost, double gap, double pres,
                          double dres, double step, double sigma) {
  if (!options_.log_iterations) return;
  if (log_.empty()) {
    log_ =
        "iter        pcost         dcost      gap     pres     dres  kap/tau   step  sigma  "
        "time[s]\n";
  }
  char line[200];
  std::snprintf(line, sizeof(line),
                "%4d  %+.6e  %+.6e  %7.1e  %7.1e  %7.1e  %7.1e  %5.3f  %5.3f  %7.2e\n", iteration,
                pcost, dcost, gap, pres, dres, it_.kappa / it_.tau, step, sigma,
                SecondsSince(solve_start_));
  log_ += line;
}

void NativeSolver::Finish(Termination termination, const std::string& message, Solution* solution,
                          Summary* summary) {
  summary->termination = termination;
  summary->message = message;
  summary->iterations = iterations_;
  summary->primal_residual = pres_;
  summary->dual_residual = dres_;
  summary->gap = gap_;
  summary->full_log = log_;
  if (normal_ != nullptr) summary->linear_solver = normal_->name();
  const int ml = G_.num_linear();
  solution->z_linear.resize(ml);
  solution->z_cones.resize(G_.num_cones(), 3);
  VectorXd x = VectorXd::Zero(n_);
  VectorXd z = VectorXd::Zero(G_.num_rows());
  double objective = 0.0;
  switch (termination) {
    case Termination::kInfeasible: {
      // Farkas certificate y = z / (-h'z): G'y ~ 0, y in K, h'y = -1.
      z = it_.z / (-G_.h().dot(it_.z));
      objective = std::numeric_limits<double>::infinity();
      break;
    }
    case Termination::kUnbounded: {
      if (solution->certificate_x.size() != n_) {
        solution->certificate_x = it_.x / (-c_.dot(it_.x));  // c'd = -1, -G d in K
      }
      objective = -std::numeric_limits<double>::infinity();
      break;
    }
    case Termination::kInvalidProblem:
      break;
    default:
      if (it_.x.size() == n_ && it_.tau > 0.0) {
        x = it_.x / it_.tau;
        z = it_.z / it_.tau;
        objective = c_.dot(x);
      }
      break;
  }
  if (termination != Termination::kUnbounded) solution->certificate_x.resize(0);
  solution->x = x;
  solution->objective = objective;
  summary->objective = objective;
  solution->z_linear = z.head(ml);
  for (const Chunk& chunk : G_.chunks()) {
    if (chunk.cone == nullptr) continue;
    for (int k = 0; k < 3; ++k) {
      solution->z_cones.col(k).segment(chunk.first, chunk.size) = Component(z, chunk, k).matrix();
    }
  }
}

void NativeSolver::Stall(const std::string& why, Solution* solution, Summary* summary) {
  if (best_merit_ < std::numeric_limits<double>::infinity()) {
    it_ = best_;
    pres_ = best_pres_;
    dres_ = best_dres_;
    gap_ = best_gap_;
  }
  char message[320];
  std::snprintf(message, sizeof(message),
                "%s; stopped at the best iterate: primal residual %.1e, dual residual %.1e, "
                "relative gap %.1e (tolerances %.0e, %.0e)",
                why.c_str(), pres_, dres_, gap_, options_.feasibility_tolerance,
                options_.gap_tolerance);
  Finish(best_merit_ <= 1.0 ? Termination::kConverged : Termination::kNumericalFailure, message,
         solution, summary);
}

void NativeSolver::Run(Solution* solution, Summary* summary) {
  solve_start_ = Clock::now();
  ChooseNormalEquations();
  if (!StartingPoint(summary, solution)) return;

  const VectorXd& h = G_.h();
  const VectorXd& e = G_.identity();
  const double degree = G_.num_linear() + G_.num_cones();  // of K; +1 for (tau, kappa)
  const double resx0 = std::max(1.0, c_.norm());
  const double resz0 = std::max(1.0, h.norm());
  const double feastol = options_.feasibility_tolerance;
  const int N = G_.num_rows();

  VectorXd ds(N), dz(N), ds_scaled(N), dz_scaled(N), ds_affine(N), dz_affine(N), q(N), tmp(N);
  MatrixXd x12(n_, 2), z12(N, 2), gx12(N, 2), gx3(N, 1), r1(n_, 2), x3(n_, 1), z3(N, 1), r1c(n_, 1),
      r2c(N, 1), u(N, 1);
  double step = 0.0, sigma = 0.0;

  for (int iteration = 0;; ++iteration) {
    iterations_ = iteration;
    if (!ComputeScaling(G_, it_.s, it_.z, &w_)) {
      Stall("numerical failure: an iterate left the interior of the cone at iteration " +
                std::to_string(iteration),
            solution, summary);
      return;
    }
    ResidualAndSchurPass(/*with_schur=*/true);

    // Residuals of the embedding: r_x = G'z + c tau, r_z = s + G x - h tau, r_tau = kappa + c'x +
    // h'z.
    rx_ = gtz_ + it_.tau * c_;
    rz_ = it_.s + gx_ - it_.tau * h;
    const double cx = c_.dot(it_.x), hz = h.dot(it_.z);
    const double rt = it_.kappa + cx + hz;
    const double sz = it_.s.dot(it_.z);
    const double pcost = cx / it_.tau, dcost = -hz / it_.tau;
    const double gap = sz / (it_.tau * it_.tau);
    const double relgap = gap / std::max(1.0, std::min(std::abs(pcost), std::abs(dcost)));
    pres_ = rz_.norm() / it_.tau / resz0;
    dres_ = rx_.norm() / it_.tau / resx0;
    gap_ = relgap;
    LogRow(iteration, pcost, dcost, gap, pres_, dres_, step, sigma);
    const double merit =
        std::max({pres_ / feastol, dres_ / feastol, relgap / options_.gap_tolerance});
    if (merit < best_merit_) {
      best_merit_ = merit;
      best_ = it_;
      best_pres_ = pres_;
      best_dres_ = dres_;
      best_gap_ = relgap;
    } else if (merit > 1e3 * best_merit_ && best_merit_ < 1e3) {
      // Near the solution the residuals grew by orders of magnitude: rounding has taken over.
      Stall("numerical failure: the residuals grew at iteration " + std::to_string(iteration),
            solution, summary);
      return;
    }

    if (pres_ <= feastol && dres_ <= feastol && relgap <= options_.gap_tolerance) {
      char message[160];
      std::snprintf(message, sizeof(message),
                    "converged: primal residual %.1e, dual residual %.1e, relative gap %.1e", pres_,
                    dres_, relgap);
      Finish(Termination::kConverged, message, solution, summary);
      return;
    }
    // Certificates (CVXOPT conelp): z / (-h'z) with |G'z| small is a Farkas certificate;
    // x / (-c'x) with |G x + s| small is an unbounded direction.
    if (hz < 0.0 && gtz_.norm() / resx0 / (-hz) <= feastol) {
      char message[160];
      std::snprintf(message, sizeof(message),
                    "infeasible: certificate y with h'y = -1, |G'y| = %.1e", gtz_.norm() / (-hz));
      Finish(Termination::kInfeasible, message, solution, summary);
      return;
    }
    if (cx < 0.0 && (gx_ + it_.s).norm() / resz0 / (-cx) <= feastol) {
      char message[160];
      std::snprintf(message, sizeof(message),
                    "unbounded: direction d with c'd = -1, |G d + s| = %.1e",
                    (gx_ + it_.s).norm() / (-cx));
      Finish(Termination::kUnbounded, message, solution, summary);
      return;
    }
    if (iteration >= options_.max_iterations) {
      Finish(Termination::kIterationLimit,
             "iteration limit " + std::to_string(options_.max_iterations) + " reached", solution,
             summary);
      return;
    }
    if (options_.time_limit_s > 0.0 && SecondsSince(solve_start_) > options_.time_limit_s) {
      char message[96];
      std::snprintf(message, sizeof(message), "time limit of %g s reached", options_.time_limit_s);
      Finish(Termination::kTimeLimit, message, solution, summary);
      return;
    }
    if (!normal_->Factor()) {
      Stall("numerical failure: the normal equations could not be factored", solution, summary);
      return;
    }

    // (x1, z1): [0 G'; G -W^2] [x1; z1] = [-c; h]; (x2, z2): the affine predictor with
    // r1 = -r_x, r2 = -G x + tau h.
    r1.col(0) = -c_;
    r1.col(1) = -rx_;
    x12 = r1 + schur_rhs_;
    normal_->Solve(&x12);
    CompleteSolve(r1, r2_, Eigen::Vector2d(0.0, 1.0), &x12, &z12, &gx12);
    const auto x1 = x12.col(0);
    const auto z1 = z12.col(0);
    // c'dx + h'dz + dkappa = -(1 - sigma) r_tau with tau dkappa + kappa dtau = d_kappa gives
    //   dtau = (-(1 - sigma) r_tau - c'x2 - h'z2 - d_kappa / tau) / (c'x1 + h'z1 - kappa / tau).
    const double denominator = c_.dot(x1) + h.dot(z1) - it_.kappa / it_.tau;

    // Predictor: d_s = -lambda o lambda (so lambda \ d_s = -lambda), d_kappa = -tau kappa.
    const double dtau_a = (-rt - c_.dot(x12.col(1)) - h.dot(z12.col(1)) + it_.kappa) / denominator;
    dz_affine = z12.col(1) + dtau_a * z1;
    // ds from the linearised primal equation G dx + ds - h dtau = -r_z (see the corrector).
    ds_affine = -rz_ - gx12.col(1) - dtau_a * gx12.col(0) + dtau_a * h;
    Scale(G_, w_, ScalingPower::kW, dz_affine, &dz_scaled);         // W dz
    Scale(G_, w_, ScalingPower::kWInverse, ds_affine, &ds_scaled);  // W^-1 ds
    const double dkappa_a = -it_.kappa - it_.kappa * dtau_a / it_.tau;
    const double t_affine = std::max({0.0, InverseStepToBoundary(G_, w_, ds_scaled),
                                      InverseStepToBoundary(G_, w_, dz_scaled), -dtau_a / it_.tau,
                                      -dkappa_a / it_.kappa});
    const double step_affine = t_affine > 0.0 ? std::min(1.0, 1.0 / t_affine) : 1.0;
    sigma = std::pow(1.0 - step_affine, kSigmaExponent);
    // Once the gap is below its tolerance, only the residuals need to shrink: keep mu from
    // collapsing (the normal equations lose accuracy like 1/mu^2 as mu -> 0), i.e. centre more.
    if (relgap < options_.gap_tolerance) {
      sigma =
          std::max(sigma, std::min(0.9, 0.1 * options_.gap_tolerance / std::max(relgap, 1e-300)));
    }
    const double mu = (sz + it_.tau * it_.kappa) / (degree + 1.0);

    // Corrector: d_s = -lambda o lambda - (W^-1 ds_a) o (W dz_a) + sigma mu e,
    //            d_kappa = -tau kappa - dtau_a dkappa_a + sigma mu.
    // lambda \ d_s = -lambda + q with q = lambda \ (sigma mu e - (W^-1 ds_a) o (W dz_a)), so
    // r2 = -(1 - sigma) r_z - W (lambda \ d_s) = s - (1 - sigma) r_z - W q.
    JordanProduct(G_, ds_scaled, dz_scaled, &tmp);
    tmp = sigma * mu * e - tmp;
    JordanDivide(G_, w_, tmp, &q);
    const double dkappa_target = -it_.tau * it_.kappa - dtau_a * dkappa_a + sigma * mu;
    Scale(G_, w_, ScalingPower::kW, q, &tmp);  // W q
    r2c.col(0) = -(1.0 - sigma) * rz_ - tmp;
    r1c.col(0) = -(1.0 - sigma) * rx_;
    Scale(G_, w_, ScalingPower::kWInverseSquared, r2c.col(0), &tmp);
    u.col(0) = tmp;
    MultiplyGt(u, &x3);
    x3.col(0) += r1c.col(0) + gtz_;  // + G'W^-2 s = G'z
    normal_->Solve(&x3);
    CompleteSolve(r1c, r2c, VectorXd::Ones(1), &x3, &z3, &gx3);
    const double dtau =
        (-(1.0 - sigma) * rt - c_.dot(x3.col(0)) - h.dot(z3.col(0)) - dkappa_target / it_.tau) /
        denominator;
    const VectorXd dx = x3.col(0) + dtau * x1;
    dz = z3.col(0) + dtau * z1;
    // ds from the linearised primal equation G dx + ds - h dtau = -(1 - sigma) r_z. It equals
    // W (lambda \ d_s) - W^2 dz, but evaluating that form multiplies W^2 by W^-2 (inside dz), whose
    // rounding error grows like cond(W)^2 near the solution; this form keeps the primal residual
    // exact.
    ds = -(1.0 - sigma) * rz_ - gx3.col(0) - dtau * gx12.col(0) + dtau * h;
    Scale(G_, w_, ScalingPower::kWInverse, ds, &ds_scaled);
    const double dkappa = (dkappa_target - it_.kappa * dtau) / it_.tau;
    Scale(G_, w_, ScalingPower::kW, dz, &dz_scaled);
    const double t =
        std::max({0.0, InverseStepToBoundary(G_, w_, ds_scaled),
                  InverseStepToBoundary(G_, w_, dz_scaled), -dtau / it_.tau, -dkappa / it_.kappa});
    step = t > 0.0 ? std::min(1.0, kStepFraction / t) : 1.0;
    if (!std::isfinite(step) || !std::isfinite(dtau) || !dx.allFinite()) {
      Stall("numerical failure: the Newton direction is not finite at iteration " +
                std::to_string(iteration),
            solution, summary);
      return;
    }
    if (step < 1e-8) {
      Stall("numerical failure: no progress (step " + std::to_string(step) + ") at iteration " +
                std::to_string(iteration),
            solution, summary);
      return;
    }
    it_.x += step * dx;
    it_.s += step * ds;
    it_.z += step * dz;
    it_.tau += step * dtau;
    it_.kappa += step * dkappa;
  }
}

}  // namespace

void SolveNative(const Options& options, const Problem& problem, Solution* solution,
                 Summary* summary) {
  const Clock::time_point start = Clock::now();
  NativeSolver solver(options, problem);
  summary->setup_time_s += SecondsSince(start);
  const Clock::time_point solve_start = Clock::now();
  solver.Run(solution, summary);
  summary->solve_time_s = SecondsSince(solve_start);
}

}  // namespace servotune::conic::internal
