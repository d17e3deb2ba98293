#include "lti/root_groups.h"

#include <algorithm>
#include <complex>
#include <limits>

#include "servotune/sdk/lti/polynomial.h"

namespace servotune::lti::internal {

std::vector<Eigen::VectorXcd> GroupRoots(const Eigen::VectorXcd& roots) {
  std::vector<Complex> upper, lower;
  std::vector<double> real;
  for (const Complex& r : roots) {
    if (r.imag() > 0.0)
      upper.push_back(r);
    else if (r.imag() < 0.0)
      lower.push_back(r);
    else
      real.push_back(r.real());
  }
  std::vector<Eigen::VectorXcd> groups;
  // Each upper root with the lower root closest to its conjugate (exact conjugates from the
  // solvers).
  for (const Complex& u : upper) {
    if (lower.empty()) {
      real.push_back(u.real());  // unmatched (not closed under conjugation): keep the real part
      continue;
    }
    auto best = std::min_element(lower.begin(), lower.end(), [&](Complex a, Complex b) {
      return std::abs(a - std::conj(u)) < std::abs(b - std::conj(u));
    });
    groups.push_back(Eigen::Vector2cd(u, std::conj(u)));
    lower.erase(best);
  }
  for (const Complex& l : lower) real.push_back(l.real());
  std::sort(real.begin(), real.end());
  for (size_t i = 0; i + 1 < real.size(); i += 2)
    groups.push_back(Eigen::Vector2cd(real[i], real[i + 1]));
  if (real.size() % 2 == 1) groups.push_back(Eigen::VectorXcd::Constant(1, real.back()));
  return groups;
}

namespace {

Complex Representative(const Eigen::VectorXcd& group) {
  return group.size() == 2 && group[0].imag() != 0.0 ? group[0] : group.mean();
}

}  // namespace

std::vector<SectionPair> PairSections(const Eigen::VectorXcd& zeros,
                                      const Eigen::VectorXcd& poles) {
  const std::vector<Eigen::VectorXcd> den = GroupRoots(poles), num = GroupRoots(zeros);
  std::vector<int> num_of_den(den.size(), -1);
  std::vector<bool> placed(num.size(), false);
  // Second-order zero groups need second-order pole groups; place them first, closest pair first,
  // then the (at most one) first-order zero group.
  for (int degree : {2, 1}) {
    while (true) {
      double best = std::numeric_limits<double>::infinity();
      int best_n = -1, best_d = -1;
      for (size_t n = 0; n < num.size(); ++n) {
        if (placed[n] || num[n].size() != degree) continue;
        for (size_t d = 0; d < den.size(); ++d) {
          if (num_of_den[d] >= 0 || den[d].size() < degree) continue;
          // A first-order zero prefers the first-order pole: that keeps every section proper.
          const double penalty = (degree == 1 && den[d].size() == 2) ? 1e300 : 0.0;
          const double dist = std::abs(Representative(num[n]) - Representative(den[d])) + penalty;
          if (dist < best || best_n < 0) {
            best = dist;
            best_n = static_cast<int>(n);
            best_d = static_cast<int>(d);
          }
        }
      }
      if (best_n < 0) break;
      placed[best_n] = true;
      num_of_den[best_d] = best_n;
    }
  }
  std::vector<SectionPair> sections;
  for (size_t d = 0; d < den.size(); ++d) {
    SectionPair s;
    s.denominator = PolyFromRoots(den[d]);
    s.numerator = num_of_den[d] >= 0 ? PolyFromRoots(num[num_of_den[d]]) : Eigen::VectorXd::Ones(1);
    sections.push_back(std::move(s));
  }
  return sections;
}

Biquad SectionFromZ(const Eigen::VectorXd& num_z, const Eigen::VectorXd& den_z) {
  Eigen::Vector3d b = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
  b.segment(den_z.size() - num_z.size(), num_z.size()) = num_z;
  a.head(den_z.size()) = den_z;
  return {b[0], b[1], b[2], a[1], a[2]};
}

}  // namespace servotune::lti::internal
