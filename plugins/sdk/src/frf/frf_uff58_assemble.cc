// UFF dataset 58 records -> one MIMO FRF (frf_uff58.h): outputs are the response DOFs, inputs the
// reference DOFs, in order of first appearance; every pair exactly once, on one grid.
#include <cmath>
#include <cstdlib>
#include <map>
#include <numbers>
#include <optional>

#include "frf/uff58_common.h"

namespace servotune::frf::uff58 {
namespace {

const char* const kDirections[] = {"X", "Y", "Z", "RX", "RY", "RZ"};

// The DOFs in order of first appearance, and each one's index.
struct DofIndex {
  std::vector<Dof> order;
  std::map<Dof, int> index;
  int Add(const Dof& dof) {
    auto [it, inserted] = index.emplace(dof, static_cast<int>(order.size()));
    if (inserted) order.push_back(dof);
    return it->second;
  }
};

// Hz per abscissa unit: 1 for Hz (or no label), 1 / 2 pi for rad/s.
StatusOr<double> AbscissaScale(const Dataset& d, const Errors& errors) {
  // Record 8 field 1, specific data type: 17 is time, 18 frequency, 0 unknown, 1 general.
  if (d.abscissa_data_type != 0 && d.abscissa_data_type != 1 && d.abscissa_data_type != 18) {
    return errors.Field(
        d, 8, 1, d.line + 8, "abscissa specific data type",
        Format("%d; the abscissa of an FRF is frequency (18)", d.abscissa_data_type));
  }
  std::string units;
  for (char c : d.abscissa_units) units += static_cast<char>(std::tolower(c));
  if (units.empty() || units == "hz" || units == "1/s") return 1.0;
  if (units == "rad/s" || units == "rad/sec") return 0.5 / std::numbers::pi;
  return errors.Field(d, 8, 6, d.line + 8, "abscissa units label",
                      "'" + d.abscissa_units + "'; an FRF's abscissa is in Hz or rad/s");
}

// Same number of points and the same abscissa as the first FRF record.
Status CheckSameGrid(const Dataset& d, const Dataset& first, const Errors& errors) {
  if (d.points != first.points) {
    return errors.Field(d, 7, 2, d.line + 7, "number of points",
                        Format("%ld; dataset 58 #%d has %ld (every record of one FRF must have "
                               "the same grid)",
                               d.points, first.index, first.points));
  }
  for (long k = 0; k < d.points; ++k) {
    if (std::abs(d.x[k] - first.x[k]) > 1e-9 * std::abs(first.x[k])) {
      return errors.At(d, "record12", d.line,
                       Format("the abscissa of point %ld is %.12g; dataset 58 #%d has %.12g there "
                              "(every record of one FRF must have the same grid)",
                              k + 1, d.x[k], first.index, first.x[k]));
    }
  }
  return Status::Ok();
}

// Every record of one output (input) must give it the same unit.
Status CheckUnit(const Dataset& d, int record, const std::string& unit,
                 std::optional<std::string>* known, const Errors& errors) {
  if (!known->has_value()) {
    *known = unit;
    return Status::Ok();
  }
  if (unit == **known) return Status::Ok();
  return errors.Field(
      d, record, 6, d.line + record,
      record == 9 ? "ordinate numerator units" : "ordinate denominator units",
      "'" + unit + "' where an earlier record of the same DOF says '" + **known + "'");
}

}  // namespace

std::string DofName(const Dof& dof) {
  if (dof.direction == 0) return std::to_string(dof.node);
  const int d = std::abs(dof.direction);
  return std::to_string(dof.node) + ":" + (dof.direction > 0 ? "+" : "-") + kDirections[d - 1];
}

bool ParseDofName(std::string_view name, Dof* dof) {
  const std::size_t colon = name.find(':');
  const std::string node_text(name.substr(0, colon));
  char* end = nullptr;
  const long node = std::strtol(node_text.c_str(), &end, 10);
  if (node_text.empty() || *end != '\0' || node < 0 || node > 2147483647L) return false;
  dof->node = static_cast<int>(node);
  dof->direction = 0;
  if (colon == std::string_view::npos) return true;
  std::string_view dir = name.substr(colon + 1);
  int sign = 1;
  if (!dir.empty() && (dir.front() == '+' || dir.front() == '-')) {
    sign = dir.front() == '-' ? -1 : 1;
    dir.remove_prefix(1);
  }
  for (int i = 0; i < 6; ++i) {
    if (dir == kDirections[i]) {
      dof->direction = sign * (i + 1);
      return true;
    }
  }
  if (dir.size() == 1 && dir[0] >= '0' && dir[0] <= '6') {
    dof->direction = sign * (dir[0] - '0');
    return true;
  }
  return false;
}

const char* FunctionTypeName(int type) {
  static const char* const kNames[] = {"general or unknown",
                                       "time response",
                                       "auto spectrum",
                                       "cross spectrum",
                                       "frequency response function",
                                       "transmissibility",
                                       "coherence",
                                       "auto correlation",
                                       "cross correlation",
                                       "power spectral density",
                                       "energy spectral density",
                                       "probability density function",
                                       "spectrum",
                                       "cumulative frequency distribution",
                                       "peaks valley",
                                       "stress/cycles",
                                       "strain/cycles",
                                       "orbit",
                                       "mode indicator function",
                                       "force pattern",
                                       "partial power",
                                       "partial coherence",
                                       "eigenvalue",
                                       "eigenvector",
                                       "shock response spectrum",
                                       "finite impulse response filter",
                                       "multiple coherence",
                                       "order function",
                                       "phase compensation"};
  return type >= 0 && type < static_cast<int>(std::size(kNames)) ? kNames[type] : "unknown";
}

StatusOr<Frf> Assemble(const std::vector<Dataset>& datasets, const Errors& errors) {
  const Dataset* first = nullptr;
  DofIndex outputs, inputs;
  for (const Dataset& d : datasets) {
    if (d.function_type != 4) continue;
    if (first == nullptr) first = &d;
    outputs.Add(d.response);
    inputs.Add(d.reference);
  }
  if (first == nullptr) {
    return errors.File("dataset58",
                       "no frequency response function (function type 4) in the file, only "
                       "coherence");
  }
  StatusOr<double> scale = AbscissaScale(*first, errors);
  if (!scale.ok()) return scale.status();
  const int n_out = static_cast<int>(outputs.order.size());
  const int n_in = static_cast<int>(inputs.order.size());
  // A point at 0 Hz (analysers export from DC) is dropped: the FRF grid is positive.
  const long skip = first->x[0] == 0.0 ? 1 : 0;
  const long points = first->points - skip;
  Eigen::ArrayXd freq(points);
  for (long k = 0; k < points; ++k) freq[k] = first->x[k + skip] * *scale;
  Frf frf(freq, n_out, n_in);
  bool has_coherence = false;
  for (const Dataset& d : datasets) has_coherence = has_coherence || d.function_type == 6;
  if (has_coherence) frf.coherence = Eigen::ArrayXXd::Constant(points, n_out * n_in, 1.0);

  std::vector<const Dataset*> entry(n_out * n_in, nullptr), coherence(n_out * n_in, nullptr);
  std::vector<std::optional<std::string>> out_units(n_out), in_units(n_in);
  for (const Dataset& d : datasets) {
    if (Status s = CheckSameGrid(d, *first, errors); !s.ok()) return s;
    if (StatusOr<double> sc = AbscissaScale(d, errors); !sc.ok()) return sc.status();
    const auto o = outputs.index.find(d.response);
    const auto i = inputs.index.find(d.reference);
    const bool is_frf = d.function_type == 4;
    if (o == outputs.index.end() || i == inputs.index.end()) {
      return errors.Field(d, 6, 6, d.line + 6, "response node",
                          "coherence of " + DofName(d.response) + " / " + DofName(d.reference) +
                              ", a DOF pair without an FRF in the file");
    }
    const int column = o->second * n_in + i->second;
    std::vector<const Dataset*>& slot = is_frf ? entry : coherence;
    if (slot[column] != nullptr) {
      return errors.Field(d, 6, 6, d.line + 6, "response node",
                          Format("%s of response %s against reference %s is already dataset 58 "
                                 "#%d",
                                 is_frf ? "the FRF" : "the coherence", DofName(d.response).c_str(),
                                 DofName(d.reference).c_str(), slot[column]->index));
    }
    slot[column] = &d;
    for (long k = 0; k < points; ++k) {
      if (is_frf) {
        frf.values(k, column) = d.y[k + skip];
      } else {
        frf.coherence(k, column) = d.y[k + skip].real();
      }
    }
    if (!is_frf) continue;
    if (Status s = CheckUnit(d, 9, d.numerator_units, &out_units[o->second], errors); !s.ok())
      return s;
    if (Status s = CheckUnit(d, 10, d.denominator_units, &in_units[i->second], errors); !s.ok())
      return s;
  }
  for (int o = 0; o < n_out; ++o) {
    for (int i = 0; i < n_in; ++i) {
      if (entry[o * n_in + i] != nullptr) continue;
      return errors.File(
          "dataset58",
          Format("no FRF of response %s against reference %s: the file's responses "
                 "and references make a %d x %d matrix, and every entry needs one "
                 "dataset",
                 DofName(outputs.order[o]).c_str(), DofName(inputs.order[i]).c_str(), n_out, n_in));
    }
  }
  for (const Dof& dof : outputs.order) frf.output_names.push_back(DofName(dof));
  for (const Dof& dof : inputs.order) frf.input_names.push_back(DofName(dof));
  bool any_unit = false;
  for (const auto& u : out_units) any_unit = any_unit || !u->empty();
  for (const auto& u : in_units) any_unit = any_unit || !u->empty();
  if (any_unit) {
    for (const auto& u : out_units) frf.output_units.push_back(*u);
    for (const auto& u : in_units) frf.input_units.push_back(*u);
  }
  if (Status s = Validate(frf); !s.ok()) {
    return errors.At(*first, "record12", first->line + 12, s.field() + ": " + s.message());
  }
  return frf;
}

}  // namespace servotune::frf::uff58
