#include "reference.h"

#include <algorithm>
#include <cmath>

#include "servotune/sdk/text.h"

namespace servotune::multirate_ff {
namespace {

std::string Index(const std::string& field, int i) { return field + "[" + std::to_string(i) + "]"; }

Status CheckPiece(const std::string& field, uint32_t output, double start_s, double end_s,
                  double trial_length_s, int outputs) {
  if (static_cast<int>(output) >= outputs)
    return InvalidArgument(field + ".output",
                           std::to_string(output) + " is not below " + std::to_string(outputs));
  if (!(std::isfinite(start_s) && start_s >= 0.0))
    return InvalidArgument(field + ".start_s", Number(start_s) + " is negative or not finite");
  if (!(std::isfinite(end_s) && end_s > start_s))
    return InvalidArgument(
        field, "ends at " + Number(end_s) + " s, not after its start " + Number(start_s) + " s");
  if (end_s > trial_length_s)
    return InvalidArgument(field, "ends at " + Number(end_s) + " s, after trial_length_s " +
                                      Number(trial_length_s) + " s");
  return {};
}

}  // namespace

StatusOr<Reference> ReadReference(const v1::MultirateFfReference& reference, int outputs) {
  Reference out;
  out.trial_length_s = reference.trial_length_s();
  if (!(std::isfinite(out.trial_length_s) && out.trial_length_s > 0.0))
    return InvalidArgument("reference.trial_length_s",
                           Number(out.trial_length_s) + " is not positive");
  out.outputs.resize(outputs);
  for (int i = 0; i < reference.moves_size(); ++i) {
    const v1::IlcSimMove& move = reference.moves(i);
    const std::string field = Index("reference.moves", i);
    if (!(std::isfinite(move.duration_s()) && move.duration_s() > 0.0))
      return InvalidArgument(field + ".duration_s", Number(move.duration_s()) + " is not positive");
    if (!std::isfinite(move.distance())) return InvalidArgument(field + ".distance", "not finite");
    if (Status s = CheckPiece(field, move.output(), move.start_s(),
                              move.start_s() + move.duration_s(), out.trial_length_s, outputs);
        !s.ok())
      return s;
    out.outputs[move.output()].Add(
        lti::RestToRestMove(move.start_s(), move.duration_s(), move.distance()));
  }
  for (int i = 0; i < reference.segments_size(); ++i) {
    const v1::MultirateFfSegment& segment = reference.segments(i);
    const std::string field = Index("reference.segments", i);
    if (Status s = CheckPiece(field, segment.output(), segment.start_s(), segment.end_s(),
                              out.trial_length_s, outputs);
        !s.ok())
      return s;
    if (segment.coefficients_size() == 0)
      return InvalidArgument(field + ".coefficients", "is empty");
    lti::PolynomialPiece piece;
    piece.start_s = segment.start_s();
    piece.end_s = segment.end_s();
    piece.coefficients.resize(segment.coefficients_size());
    for (int k = 0; k < segment.coefficients_size(); ++k) {
      if (!std::isfinite(segment.coefficients(k)))
        return InvalidArgument(Index(field + ".coefficients", k), "not finite");
      piece.coefficients[k] = segment.coefficients(k);
    }
    out.outputs[segment.output()].Add(std::move(piece));
  }
  if (reference.moves_size() + reference.segments_size() == 0)
    return InvalidArgument("reference", "no moves and no segments");
  return out;
}

namespace {

// An upper bound of |r^(k)| over the signal: per piece sum_j |c_j| j!/(j-k)! length^(j-k).
double DerivativeBound(const lti::PiecewisePolynomial& r, int k) {
  double bound = 0.0;
  for (const lti::PolynomialPiece& p : r.pieces()) {
    const double length = p.end_s - p.start_s;
    for (Eigen::Index j = k; j < p.coefficients.size(); ++j) {
      double c = std::abs(p.coefficients[j]);
      for (int d = 0; d < k; ++d) c *= static_cast<double>(j - d);
      bound += c * std::pow(length, static_cast<double>(j - k));
    }
  }
  return bound;
}

}  // namespace

Status CheckSmoothness(const Reference& reference, const std::vector<int>& relative_degrees) {
  for (size_t o = 0; o < reference.outputs.size(); ++o) {
    const lti::PiecewisePolynomial& r = reference.outputs[o];
    for (int k = 0; k < relative_degrees[o]; ++k) {
      const double scale = DerivativeBound(r, k);
      for (double t : r.Breakpoints()) {
        if (std::abs(r.Jump(t, k)) <= 1e-9 * scale) continue;
        return InvalidArgument(
            "reference", "r_" + std::to_string(o) + (k ? " derivative " + std::to_string(k) : "") +
                             " jumps by " + Number(r.Jump(t, k)) + " at t = " + Number(t) +
                             " s: output " + std::to_string(o) + " has relative degree " +
                             std::to_string(relative_degrees[o]) + ", so r and its first " +
                             std::to_string(relative_degrees[o] - 1) +
                             " derivatives must be continuous");
      }
    }
  }
  return {};
}

}  // namespace servotune::multirate_ff
