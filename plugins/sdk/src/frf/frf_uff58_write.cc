// UFF dataset 58 / 58b writer (frf_uff58.h): one complex double dataset per FRF entry, one real
// double dataset per coherence entry, uneven abscissa in Hz, in the record formats of the
// specification.
#include <bit>
#include <cstring>

#include "frf/uff58_common.h"
#include "servotune/sdk/frf_uff58.h"
#include "servotune/sdk/text_file.h"

namespace servotune::frf {
namespace {

using uff58::Dof;

// The DOF of each output (input): from its name when that reads as one, else node i + 1.
std::vector<Dof> Dofs(const std::vector<std::string>& names, int count) {
  std::vector<Dof> dofs(count);
  bool all_named = static_cast<int>(names.size()) == count;
  for (int i = 0; all_named && i < count; ++i) all_named = uff58::ParseDofName(names[i], &dofs[i]);
  if (!all_named) {
    for (int i = 0; i < count; ++i) dofs[i] = {i + 1, 0};
  }
  return dofs;
}

std::string UnitLabel(const std::vector<std::string>& units, int i) {
  if (units.empty() || units[i].empty()) return "NONE";
  return units[i].substr(0, 20);
}

void AppendLittleEndian(double v, std::string* out) {
  unsigned char raw[8];
  std::memcpy(raw, &v, 8);
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw, raw + 8);
  out->append(reinterpret_cast<const char*>(raw), 8);
}

struct Record {
  int function_type;  // 4 FRF, 6 coherence
  int id;
  Dof response, reference;
  std::string description, response_units, reference_units;
};

// Identifier line and records 1-11.
void AppendHeader(const Record& r, long points, Uff58Encoding encoding, std::string* out) {
  const bool complex = r.function_type == 4;
  const long bytes = points * (complex ? 3 : 2) * 8;
  *out += Format("%6d\n", -1);
  if (encoding == Uff58Encoding::kBinary) {
    *out += Format("%6db%6d%6d%12d%12ld%6d%6d%12d%12d\n", 58, 1, 2, 11, bytes, 0, 0, 0, 0);
  } else {
    *out += Format("%6d\n", 58);
  }
  *out += Format("%-80.80s\n", r.description.c_str());
  *out += Format("%-80s\n", "servotune");
  *out += Format("%-80s\n", "NONE");
  *out += Format("%-80s\n", "NONE");
  *out += Format("%-80s\n", "NONE");
  *out += Format("%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d\n", r.function_type, r.id, 1, 0, "NONE",
                 r.response.node, r.response.direction, "NONE", r.reference.node,
                 r.reference.direction);
  *out += Format("%10d%10ld%10d%13.5E%13.5E%13.5E\n", complex ? 6 : 4, points, 0, 0.0, 0.0, 0.0);
  *out += Format("%10d%5d%5d%5d %-20s %-20s\n", 18, 0, 0, 0, "Frequency", "Hz");
  *out += Format("%10d%5d%5d%5d %-20s %-20s\n", 0, 0, 0, 0, complex ? "Response" : "Coherence",
                 r.response_units.c_str());
  *out += Format("%10d%5d%5d%5d %-20s %-20s\n", 0, 0, 0, 0, complex ? "Reference" : "NONE",
                 r.reference_units.c_str());
  *out += Format("%10d%5d%5d%5d %-20s %-20s\n", 0, 0, 0, 0, "NONE", "NONE");
}

// Record 12 and the closing delimiter: complex uneven Format(E13.5,2E20.12), real uneven
// Format(2(E13.5,E20.12)); 58b: the same numbers as doubles, the delimiter right after them.
void AppendValues(const Eigen::ArrayXd& f, const Eigen::ArrayXcd* values,
                  const Eigen::ArrayXd* coherence, Uff58Encoding encoding, std::string* out) {
  const long points = f.size();
  if (encoding == Uff58Encoding::kBinary) {
    for (long k = 0; k < points; ++k) {
      AppendLittleEndian(f[k], out);
      if (values != nullptr) {
        AppendLittleEndian((*values)[k].real(), out);
        AppendLittleEndian((*values)[k].imag(), out);
      } else {
        AppendLittleEndian((*coherence)[k], out);
      }
    }
  } else if (values != nullptr) {
    for (long k = 0; k < points; ++k) {
      *out += Format("%13.5E%20.12E%20.12E\n", f[k], (*values)[k].real(), (*values)[k].imag());
    }
  } else {
    for (long k = 0; k < points; ++k) {
      *out += Format("%13.5E%20.12E", f[k], (*coherence)[k]);
      if (k % 2 == 1 || k + 1 == points) *out += "\n";
    }
  }
  *out += Format("%6d\n", -1);
}

}  // namespace

StatusOr<std::string> Uff58Text(const Frf& frf, Uff58Encoding encoding) {
  if (Status s = Validate(frf); !s.ok()) return s;
  const std::vector<Dof> responses = Dofs(frf.output_names, frf.outputs);
  const std::vector<Dof> references = Dofs(frf.input_names, frf.inputs);
  std::string out;
  int id = 0;
  const bool has_coherence = frf.coherence.size() > 0;
  for (int pass = 0; pass < (has_coherence ? 2 : 1); ++pass) {
    for (int o = 0; o < frf.outputs; ++o) {
      for (int i = 0; i < frf.inputs; ++i) {
        Record r;
        r.function_type = pass == 0 ? 4 : 6;
        r.id = ++id;
        r.response = responses[o];
        r.reference = references[i];
        r.description = (frf.name.empty() ? std::string("FRF") : frf.name) + " " +
                        (pass == 0 ? "H" : "coherence") + "(" + uff58::DofName(r.response) + " / " +
                        uff58::DofName(r.reference) + ")";
        r.response_units = pass == 0 ? UnitLabel(frf.output_units, o) : "NONE";
        r.reference_units = pass == 0 ? UnitLabel(frf.input_units, i) : "NONE";
        AppendHeader(r, frf.points(), encoding, &out);
        const int column = frf.column(o, i);
        if (pass == 0) {
          const Eigen::ArrayXcd values = frf.values.col(column);
          AppendValues(frf.freq_hz, &values, nullptr, encoding, &out);
        } else {
          const Eigen::ArrayXd coherence = frf.coherence.col(column);
          AppendValues(frf.freq_hz, nullptr, &coherence, encoding, &out);
        }
      }
    }
  }
  return out;
}

Status WriteUff58(const std::string& path, const Frf& frf, Uff58Encoding encoding) {
  StatusOr<std::string> text = Uff58Text(frf, encoding);
  if (!text.ok()) return text.status();
  return internal::WriteTextFile(path, *text);
}

}  // namespace servotune::frf
