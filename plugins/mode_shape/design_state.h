// What the mode_shape design (design.cc) leaves for the result assembly (result.h).
#pragma once

#include <string>
#include <vector>

#include "mode_shape.h"
#include "notches.h"
#include "servotune/sdk/mimo/grid_minimum.h"

namespace servotune::mode_shape {

// One target mode: its lines, its mode shape, and how much of the resonance the transformation
// leaves in the other columns (rows, output side) of M = H T_in,i.
struct ModeWork {
  double target_hz = 0.0;  // as requested, or the resonance found
  ModeLines lines;         // the peak (the notch frequency) and the grid lines of J
  ModeShapeEstimate estimate;
  double other_columns_db = 0.0;
  double removed_from_other_columns_db = 0.0;
};

struct ModeShapeDesign {
  std::vector<ModeWork> modes;
  std::vector<NotchSite> sites;            // one per mode, at its peak
  TunedNotches directional;                // the directional notches, tuned together
  std::vector<TunedNotches> conventional;  // per decoupled loop, one notch per mode
  mimo::GridMinimum loci_before, loci_after, loci_conventional;
  std::string explanation;  // non-empty: what failed, or where no notch went
  bool feasible = false;
};

}  // namespace servotune::mode_shape
