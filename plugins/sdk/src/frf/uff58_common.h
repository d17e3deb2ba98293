// What the UFF dataset 58 reader, the assembler and the writer share (frf_uff58.h): a dataset as
// read, the error form that names dataset, record and field, and the DOF names.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"

namespace servotune::frf::uff58 {

// A degree of freedom: node and direction (0 scalar, 1..3 +X..+Z, 4..6 +RX..+RZ, negative: -).
struct Dof {
  int node = 0;
  int direction = 0;
  bool operator<(const Dof& o) const {
    return node != o.node ? node < o.node : direction < o.direction;
  }
  bool operator==(const Dof& o) const { return node == o.node && direction == o.direction; }
};

// "101:+Z", "7:-RX", "12" (scalar).
std::string DofName(const Dof& dof);
// The inverse of DofName; also accepts "<node>:<direction number>". False if `name` is neither.
bool ParseDofName(std::string_view name, Dof* dof);

// "frequency response function", "coherence", ... (record 6 field 1).
const char* FunctionTypeName(int type);

// The 58b identifier line's fields.
struct BinaryHeader {
  int byte_order = 1;    // 1 little endian, 2 big endian
  int float_format = 2;  // 2 IEEE 754
  int ascii_lines = 11;
  std::int64_t bytes = 0;
};

// One dataset 58 as read.
struct Dataset {
  int index = 0;  // 1-based among the file's datasets 58
  int line = 0;   // of its identifier line
  int function_type = 0;
  Dof response, reference;
  int ordinate_type = 0;
  long points = 0;
  bool even = false;
  double x_min = 0.0, x_increment = 0.0;
  int abscissa_data_type = 0;
  std::string abscissa_units, numerator_units, denominator_units;
  std::vector<double> x;
  std::vector<Complex> y;
  bool complex() const { return ordinate_type == 5 || ordinate_type == 6; }
  int values_per_point() const { return (complex() ? 2 : 1) + (even ? 0 : 1); }
};

// Errors name the dataset, record and field in `field` ("dataset58[3].record7.field2"), and the
// file and line in the message.
class Errors {
 public:
  explicit Errors(std::string_view source) : source_(source) {}
  Status At(const Dataset& d, const std::string& where, int line, const std::string& what) const {
    return InvalidArgument(Format("dataset58[%d].%s", d.index, where.c_str()),
                           Format("%s:%d: %s", source_.c_str(), line, what.c_str()));
  }
  Status Field(const Dataset& d, int record, int field, int line, const char* name,
               const std::string& what) const {
    return At(d, Format("record%d.field%d", record, field), line,
              Format("record %d field %d (%s): %s", record, field, name, what.c_str()));
  }
  // An error of the file as a whole.
  Status File(const std::string& field, const std::string& what) const {
    return InvalidArgument(field, source_ + ": " + what);
  }
  Status Truncated(const Dataset& d, int record, int line) const {
    return At(d, Format("record%d", record), line,
              Format("the file ends inside record %d of the dataset 58 that starts on line %d "
                     "(a truncated file?)",
                     record, d.line));
  }

 private:
  std::string source_;
};

// The datasets as one MIMO FRF (frf_uff58.h: outputs by response DOF, inputs by reference DOF,
// coherence from type 6, units from records 9 and 10), validated.
StatusOr<Frf> Assemble(const std::vector<Dataset>& datasets, const Errors& errors);

}  // namespace servotune::frf::uff58
