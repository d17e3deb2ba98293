// Grouping the roots of a real polynomial into real factors of degree <= 2, and pairing zero
// factors with pole factors into second-order sections (used by Tustin() and by the resonant
// filter's discrete cascade). Works in any variable: factors are monic, in descending powers.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "servotune/sdk/lti/biquad.h"

namespace servotune::lti::internal {

struct SectionPair {
  Eigen::VectorXd numerator;    // monic, degree 0..2, descending powers
  Eigen::VectorXd denominator;  // monic, degree 1..2, descending powers
};

// Complex roots with their conjugates, real roots in adjacent pairs (sorted), one real factor left
// for an odd count.
std::vector<Eigen::VectorXcd> GroupRoots(const Eigen::VectorXcd& roots);

// One section per pole group; each zero group goes with the nearest pole group of at least its
// degree (greedy on the distance between representative roots). Needs #zeros <= #poles.
std::vector<SectionPair> PairSections(const Eigen::VectorXcd& zeros, const Eigen::VectorXcd& poles);

// A biquad from z-factors monic in descending powers, numerator degree <= denominator degree <= 2:
// prod (z - z_i) / prod (z - p_i) = q^(dd - dn) num(q) / den(q) with q = z^-1, so the
// z-coefficients are the q-coefficients, the numerator delayed by the degree difference.
Biquad SectionFromZ(const Eigen::VectorXd& num_z, const Eigen::VectorXd& den_z);

}  // namespace servotune::lti::internal
