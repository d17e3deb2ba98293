// The cones of the native interior-point method (cone_algebra.h).
#include "conic/cone_algebra.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace servotune::conic::internal {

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

}  // namespace servotune::conic::internal
