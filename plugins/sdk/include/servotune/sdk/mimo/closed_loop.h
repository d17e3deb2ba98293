// Closed-loop FRFs per frequency for negative feedback u = -C y (output side, M 7.7):
// L = P C, S = (I + L)^-1, T = L (I + L)^-1 = I - S, process sensitivity S P, control sensitivity
// C S. All on the common grid; nothing is interpolated.
#pragma once

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::mimo {

// S = (I + L)^-1 at every grid point of a square loop. Where I + L is singular (a closed-loop pole
// on the grid) the result is an invalid argument naming the point.
StatusOr<frf::Frf> Sensitivity(const frf::Frf& loop);
// T = L (I + L)^-1 = I - S.
StatusOr<frf::Frf> ComplementarySensitivity(const frf::Frf& loop);

// P C on the common grid (P outputs x inputs, C inputs x outputs).
StatusOr<frf::Frf> LoopGain(const frf::Frf& plant, const frf::Frf& controller);

struct ClosedLoop {
  frf::Frf loop;                 // L = P C
  frf::Frf sensitivity;          // S = (I + P C)^-1
  frf::Frf complementary;        // T = I - S
  frf::Frf process_sensitivity;  // S P (disturbance at the plant input to the output)
  frf::Frf control_sensitivity;  // C S (output disturbance / reference to the plant input)
};
// The closed loop of plant P and controller C (for a decentralised controller, C is diagonal;
// any C of size inputs x outputs works).
StatusOr<ClosedLoop> CloseLoop(const frf::Frf& plant, const frf::Frf& controller);

}  // namespace servotune::mimo
