// The approaches of a request (M Table 2.1, M 3.4): parsed and checked against the model, the
// default family when none is given, and each built into its FeedforwardLaw. MIMO multirate
// designs without multiplicities rank every set by sigma_c1(B) (3.4.3) and take the largest.
#pragma once

#include <string>
#include <vector>

#include "feedforward_law.h"
#include "model.h"
#include "multiplicative.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/multirate_ff.pb.h"
#include "zeros.h"

namespace servotune::multirate_ff {

struct Approach {
  std::string name, kind;
  std::vector<int> modes;
  ZeroGroup single_rate_zeros = ZeroGroup::kIntrinsic;
  std::vector<int> multiplicities;  // empty: choose (MIMO) or {order} (SISO)
  std::string field;                // "approaches[i]", for errors
};

// Errors name "approaches[i].<field>".
StatusOr<std::vector<Approach>> ReadApproaches(
    const google::protobuf::RepeatedPtrField<v1::MultirateFfApproach>& approaches,
    const Model& model);

// single_rate, multirate, and for SISO modal models with >= 2 modes: additive per mode, then
// multiplicative per mode with the intrinsic and with the discretisation zeros in G_sr (M 2.101:
// cases 1..8 of Table 2.1), keeping only the decompositions that exist for the model.
std::vector<Approach> DefaultApproaches(const Model& model, const DiscreteZeros* zeros,
                                        double delta);

// One set of input multiplicities and what became of it.
struct MultiplicityCandidate {
  std::vector<int> multiplicities;
  int frame_samples = 0;
  double sigma_c1 = 0.0;
  bool admissible = false;
  std::string reason;
};

struct BuiltLaw {
  FeedforwardLaw law;
  std::vector<MultiplicityCandidate> candidates;  // when the multiplicities were chosen
};

// `zeros` is needed by multiplicative approaches (SISO).
StatusOr<BuiltLaw> BuildLaw(const Approach& approach, const Model& model, double delta,
                            const DiscreteZeros* zeros);

}  // namespace servotune::multirate_ff
