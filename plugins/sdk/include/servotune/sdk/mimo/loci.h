// Characteristic loci (M Def. 1.7, H §4): the eigenvalues lambda_i(j w_k) of a square loop
// L(j w_k) = P(j w_k) C(j w_k), tracked as n continuous curves across frequency, their distance to
// -1 (or to a circle around it: H tunes until the loci stay outside the radius-0.5 circle), and the
// generalized Nyquist test (M Def. 1.6-1.7) counted on the grid.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/grid_minimum.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/status.h"

namespace servotune::mimo {

using Complex = std::complex<double>;

// The eigenvalues of one square complex matrix (closed form for n <= 2), in no particular order.
Eigen::VectorXcd LoopEigenvalues(const Eigen::MatrixXcd& loop);

struct CharacteristicLoci {
  Eigen::ArrayXd freq_hz;        // K, the loop's grid [Hz]
  Eigen::ArrayXXcd eigenvalues;  // K x n; column i is locus i, continuous over frequency
};

// The loci of a square loop FRF. At k = 0 the eigenvalues are taken in LoopEigenvalues' order; at
// every later point they are matched to the loci by the minimum total distance |lambda - predicted|
// (an exact assignment, Hungarian method), where `predicted` extrapolates each locus linearly in
// log f from its two previous points, so two loci that cross each other keep their identity. The
// grid must be dense enough that a locus moves less between neighbours than the loci are apart.
StatusOr<CharacteristicLoci> TrackCharacteristicLoci(const frf::Frf& loop);

// min over k, i of |lambda_i(j w_k) - point| and where (channel = locus).
GridMinimum LociDistanceToPoint(const CharacteristicLoci& loci, Complex point = {-1.0, 0.0});

// The margins of each tracked locus (column i of loci.eigenvalues), read by SisoMargins: its
// crossings of the unit circle and of the negative real axis. Scaling L by k, turning it by
// e^{-j phi} or delaying every channel by tau multiplies every eigenvalue alike, and det(I + L)
// vanishes when one eigenvalue reaches -1, so these are the margins for a gain, phase or delay
// change common to all loops. A locus is only as continuous as the tracking makes it: where two
// eigenvalues meet, which locus continues which is a choice, but the set of crossings of all loci
// together does not depend on it.
StatusOr<std::vector<LoopMargins>> LociMargins(const CharacteristicLoci& loci);

// The signed distance of the loci to the circle |z - centre| = radius: min |lambda - centre| -
// radius, negative when a locus enters the circle (centre -1, radius 0.5 is the rule of H §4).
GridMinimum LociDistanceToCircle(const CharacteristicLoci& loci, Complex centre, double radius);

// The same distance straight from the loop, without tracking (the cheap form an optimiser calls
// in its inner loop): min over k and all eigenvalues of |lambda - centre| - radius.
StatusOr<GridMinimum> MinimumLociDistance(const frf::Frf& loop, Complex centre = {-1.0, 0.0},
                                          double radius = 0.0);

// Generalized Nyquist test (M Def. 1.6/1.7) on a one-sided grid.
struct NyquistOptions {
  // P_ol: poles of L in the open right half plane (continuous time) or outside the unit circle
  // (sampled data), excluding poles at s = 0 / z = 1.
  int open_loop_unstable_poles = 0;
  // Poles of det L at s = 0 (z = 1), i.e. integrators of the loop, which the D-contour indents
  // around. -1: estimated from the slope of log|det L| over the two lowest grid points.
  int poles_at_origin = -1;
};

struct NyquistResult {
  // Anticlockwise encirclements of -1 by the loci taken together, i.e. of 0 by det(I + L) (the
  // sum of the loci's winding numbers about -1), over the whole contour.
  int encirclements = 0;
  int poles_at_origin = 0;             // as given or estimated
  int closed_loop_unstable_poles = 0;  // Z = P_ol - encirclements
  bool stable = false;                 // Z == 0 and det(I + L) != 0 on the grid
  GridMinimum min_return_difference;   // min_k |det(I + L(j w_k))|
};

// Counts the winding of det(I + L) = prod_i (1 + lambda_i) on the grid and closes the contour
// from the data, assuming: the loop is real-rational, so L(-j w) = conj L(j w) and the negative
// frequencies add the same winding as the positive ones; the grid runs from a low frequency, where
// each locus is within 90 deg of its asymptote c / (j w)^p, to a high one where L is small or real
// (for sampled data: up to the Nyquist frequency 1 / (2 sample_time_s)); and the phase of
// det(I + L) changes by less than 180 deg between grid neighbours (dense around resonances).
// The small indentation around s = 0 adds -poles_at_origin * 180 deg, the arc at infinity (or the
// wrap at the Nyquist frequency) the short way back to the real axis.
StatusOr<NyquistResult> NyquistStability(const frf::Frf& loop, const NyquistOptions& options = {});

}  // namespace servotune::mimo
