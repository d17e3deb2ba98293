#include "approach.h"

#include <algorithm>
#include <cmath>

#include "servotune/sdk/lti/multirate.h"

namespace servotune::multirate_ff {
namespace {

std::string SetText(const std::vector<int>& v) {
  std::string text;
  for (size_t i = 0; i < v.size(); ++i) text += (i ? ", " : "") + std::to_string(v[i]);
  return text;
}

StatusOr<std::vector<int>> ReadModes(const google::protobuf::RepeatedField<uint32_t>& modes,
                                     const Model& model, const std::string& field) {
  if (modes.empty()) return InvalidArgument(field, "select at least one mode");
  std::vector<int> out;
  for (int i = 0; i < modes.size(); ++i) {
    const int mode = static_cast<int>(modes[i]);
    const std::string at = field + "[" + std::to_string(i) + "]";
    if (mode >= model.modes)
      return InvalidArgument(at, std::to_string(mode) + " is not below the " +
                                     std::to_string(model.modes) + " modes of the model");
    if (std::find(out.begin(), out.end(), mode) != out.end())
      return InvalidArgument(at, std::to_string(mode) + " is selected twice");
    out.push_back(mode);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The multirate law of one set, or why the set is refused.
StatusOr<FeedforwardLaw> TrackingLaw(const Approach& a, const Model& model, double delta,
                                     const std::vector<int>& sigma) {
  return a.kind == "additive" ? AdditiveLaw(model, delta, a.modes, sigma, a.field)
                              : MultirateLaw(model, delta, sigma, a.field);
}

}  // namespace

StatusOr<std::vector<Approach>> ReadApproaches(
    const google::protobuf::RepeatedPtrField<v1::MultirateFfApproach>& approaches,
    const Model& model) {
  std::vector<Approach> out;
  for (int i = 0; i < approaches.size(); ++i) {
    const v1::MultirateFfApproach& in = approaches[i];
    Approach a;
    a.field = "approaches[" + std::to_string(i) + "]";
    a.kind = in.kind();
    a.name = in.name().empty() ? a.kind : in.name();
    if (a.kind != "single_rate" && a.kind != "multirate" && a.kind != "additive" &&
        a.kind != "multiplicative")
      return InvalidArgument(a.field + ".kind", "'" + a.kind +
                                                    "' is not single_rate, multirate, additive "
                                                    "or multiplicative");
    const bool decomposes = a.kind == "additive" || a.kind == "multiplicative";
    if (decomposes && !model.modal)
      return InvalidArgument(a.field + ".kind", a.kind +
                                                    " selects modes: give the model in modal "
                                                    "form (model.modes)");
    if (decomposes) {
      auto modes = ReadModes(in.modes(), model, a.field + ".modes");
      if (!modes.ok()) return modes.status();
      a.modes = *modes;
    } else if (!in.modes().empty()) {
      return InvalidArgument(a.field + ".modes", a.kind + " selects no modes");
    }
    if (a.kind == "multiplicative") {
      if (model.inputs() != 1)
        return InvalidArgument(a.field + ".kind",
                               "the multiplicative decomposition is "
                               "implemented for SISO models");
      if (in.single_rate_zeros() == "intrinsic") {
        a.single_rate_zeros = ZeroGroup::kIntrinsic;
      } else if (in.single_rate_zeros() == "discretization") {
        a.single_rate_zeros = ZeroGroup::kDiscretization;
      } else {
        return InvalidArgument(
            a.field + ".single_rate_zeros",
            "'" + in.single_rate_zeros() + "' is not intrinsic or discretization");
      }
    }
    for (uint32_t sigma : in.multiplicities()) a.multiplicities.push_back(static_cast<int>(sigma));
    if (!a.multiplicities.empty() && a.kind != "multirate" && a.kind != "additive")
      return InvalidArgument(a.field + ".multiplicities", a.kind + " has no input multiplicities");
    out.push_back(std::move(a));
  }
  return out;
}

std::vector<Approach> DefaultApproaches(const Model& model, const DiscreteZeros* zeros,
                                        double delta) {
  std::vector<Approach> out;
  out.push_back({"single-rate", "single_rate", {}, ZeroGroup::kIntrinsic, {}, "approaches"});
  out.push_back({"multirate", "multirate", {}, ZeroGroup::kIntrinsic, {}, "approaches"});
  if (!model.modal || model.inputs() != 1 || model.modes < 2) return out;
  for (int k = 0; k < model.modes; ++k)
    out.push_back({"additive {" + std::to_string(k) + "}",
                   "additive",
                   {k},
                   ZeroGroup::kIntrinsic,
                   {},
                   "approaches"});
  if (zeros == nullptr) return out;
  for (int k = 0; k < model.modes; ++k) {
    for (ZeroGroup g : {ZeroGroup::kIntrinsic, ZeroGroup::kDiscretization}) {
      Approach a{"multiplicative {" + std::to_string(k) + "}, G_sr " +
                     (g == ZeroGroup::kIntrinsic ? "intrinsic" : "discretization") + " zeros",
                 "multiplicative",
                 {k},
                 g,
                 {},
                 "approaches"};
      if (MultiplicativeLaw(model, delta, a.modes, g, *zeros, a.field).ok())
        out.push_back(std::move(a));
    }
  }
  return out;
}

StatusOr<BuiltLaw> BuildLaw(const Approach& a, const Model& model, double delta,
                            const DiscreteZeros* zeros) {
  BuiltLaw built;
  if (a.kind == "single_rate") {
    auto law = SingleRateLaw(model, delta);
    if (!law.ok()) return law.status();
    built.law = *std::move(law);
    return built;
  }
  if (a.kind == "multiplicative") {
    if (zeros == nullptr)
      return InvalidArgument(a.field + ".kind", "the discrete zeros of the model are unavailable");
    auto law = MultiplicativeLaw(model, delta, a.modes, a.single_rate_zeros, *zeros, a.field);
    if (!law.ok()) return law.status();
    built.law = *std::move(law);
    return built;
  }
  // multirate / additive: the order tracked and the inputs that share it.
  const int order = a.kind == "additive" ? 2 * static_cast<int>(a.modes.size()) : model.states();
  const int inputs = model.inputs();
  if (!a.multiplicities.empty() || inputs == 1) {
    const std::vector<int> sigma =
        a.multiplicities.empty() ? std::vector<int>{order} : a.multiplicities;
    auto law = TrackingLaw(a, model, delta, sigma);
    if (!law.ok()) return law.status();
    built.law = *std::move(law);
    return built;
  }
  // (3.4.3): every set, the largest sigma_c1(B) wins.
  int chosen = -1;
  StatusOr<FeedforwardLaw> best = Status(StatusCode::kInfeasible, "no admissible multiplicities");
  std::string reasons;
  for (const std::vector<int>& sigma : lti::MultiplicitySets(order, inputs)) {
    MultiplicityCandidate c;
    c.multiplicities = sigma;
    c.frame_samples = *std::max_element(sigma.begin(), sigma.end());
    auto law = TrackingLaw(a, model, delta, sigma);
    if (law.ok()) {
      c.admissible = true;
      c.sigma_c1 = law->sigma_c1;
      if (chosen < 0 || c.sigma_c1 > built.candidates[chosen].sigma_c1) {
        chosen = static_cast<int>(built.candidates.size());
        best = law;
      }
    } else {
      c.reason = law.status().message();
      reasons += "\n  (" + SetText(sigma) + "): " + c.reason;
    }
    built.candidates.push_back(std::move(c));
  }
  if (chosen < 0)
    return InvalidArgument(a.field + ".multiplicities",
                           "no set of input multiplicities gives an invertible B:" + reasons);
  built.law = *std::move(best);
  return built;
}

}  // namespace servotune::multirate_ff
