// Decibels of a magnitude ratio: the one conversion the plugins' reports and margins use.
#pragma once

#include <cmath>

namespace servotune {

// 20 log10(magnitude): -inf at 0, NaN below.
inline double Db(double magnitude) { return 20.0 * std::log10(magnitude); }

// The magnitude ratio of `db` decibels: 10^(db / 20).
inline double FromDb(double db) { return std::pow(10.0, db / 20.0); }

}  // namespace servotune
