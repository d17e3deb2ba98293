// UFF dataset 58 / 58b reader (frf_uff58.h): the file is cut into datasets at the "-1" delimiter
// lines; each dataset 58 is parsed record by record as the specification lays them out
// (fixed-width fields for records 6 and 8-11, numbers for 7 and 12), then the datasets are
// assembled into one MIMO FRF by DOF.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>

#include "frf/uff58_common.h"
#include "servotune/sdk/frf_uff58.h"
#include "servotune/sdk/text.h"
#include "servotune/sdk/text_file.h"

namespace servotune::frf {
namespace {

using uff58::Dataset;
using uff58::Errors;

// Lines of the file with their 1-based numbers, and raw byte access for 58b's binary block.
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}
  bool AtEnd() const { return pos_ >= bytes_.size(); }
  int line() const { return line_; }  // the number of the line last read

  std::optional<std::string_view> NextLine() {
    if (AtEnd()) return std::nullopt;
    const char* begin = bytes_.data() + pos_;
    const void* newline = std::memchr(begin, '\n', bytes_.size() - pos_);
    const std::size_t length =
        newline ? static_cast<const char*>(newline) - begin : bytes_.size() - pos_;
    pos_ += length + (newline ? 1 : 0);
    ++line_;
    std::string_view line(begin, length);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }
  // The next n bytes, or nullopt (and nothing consumed) when fewer remain.
  std::optional<std::string_view> Bytes(std::size_t n) {
    if (bytes_.size() - pos_ < n) return std::nullopt;
    std::string_view block = bytes_.substr(pos_, n);
    pos_ += n;
    return block;
  }
  // Skips one line break (58b writers differ on whether one follows the binary block).
  void SkipLineBreak() {
    if (pos_ < bytes_.size() && bytes_[pos_] == '\r') ++pos_;
    if (pos_ < bytes_.size() && bytes_[pos_] == '\n') ++pos_;
  }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool IsDelimiter(std::string_view line) { return Trim(line) == "-1"; }

// Columns [start, start + width) of a fixed-width line (lines may be cut short: blank).
std::string_view Columns(std::string_view line, std::size_t start, std::size_t width) {
  if (start >= line.size()) return {};
  return Trim(line.substr(start, width));
}

std::optional<long> ParseInt(std::string_view text) {
  text = Trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  long value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// A Fortran real: E or D exponent ("1.5D+03"), an optional leading '+'.
std::optional<double> ParseReal(std::string_view text) {
  text = Trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  std::string s(text);
  for (char& c : s) {
    if (c == 'D' || c == 'd') c = 'E';
  }
  double value = 0.0;
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return value;
}

// "'text' what", built without operator+ chains (GCC 12 warns falsely on those, -Wrestrict).
std::string Quoted(std::string_view text, std::string_view what) {
  std::string q;
  q.reserve(text.size() + what.size() + 3);
  q += '\'';
  q.append(text);
  q += "' ";
  q.append(what);
  return q;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t at = 0;
  while (at < line.size()) {
    while (at < line.size() && (line[at] == ' ' || line[at] == '\t')) ++at;
    std::size_t end = at;
    while (end < line.size() && line[end] != ' ' && line[end] != '\t') ++end;
    if (end > at) tokens.push_back(line.substr(at, end - at));
    at = end;
  }
  return tokens;
}

// Record 6, Format(2(I5,I10),2(1X,10A1,I10,I4)).
Status ParseRecord6(std::string_view line, int line_number, const Errors& errors, Dataset* d) {
  struct IntField {
    int field;
    std::size_t start, width;
    const char* name;
    int* out;
  };
  int function_id = 0, version = 0, load_case = 0;
  const IntField fields[] = {
      {1, 0, 5, "function type", &d->function_type},
      {2, 5, 10, "function identification number", &function_id},
      {3, 15, 5, "version number", &version},
      {4, 20, 10, "load case", &load_case},
      {6, 41, 10, "response node", &d->response.node},
      {7, 51, 4, "response direction", &d->response.direction},
      {9, 66, 10, "reference node", &d->reference.node},
      {10, 76, 4, "reference direction", &d->reference.direction},
  };
  for (const IntField& f : fields) {
    const std::string_view text = Columns(line, f.start, f.width);
    const std::optional<long> value = ParseInt(text);
    if (!value) {
      return errors.Field(*d, 6, f.field, line_number, f.name, Quoted(text, "is not an integer"));
    }
    *f.out = static_cast<int>(*value);
  }
  for (const auto& [dof, field] : {std::pair{&d->response, 7}, std::pair{&d->reference, 10}}) {
    if (std::abs(dof->direction) > 6) {
      return errors.Field(*d, 6, field, line_number,
                          field == 7 ? "response direction" : "reference direction",
                          Format("%d is not a direction (0 scalar, +-1..3 translation, "
                                 "+-4..6 rotation)",
                                 dof->direction));
    }
  }
  if (d->function_type != 4 && d->function_type != 6) {
    return errors.Field(
        *d, 6, 1, line_number, "function type",
        Format("%d (%s): an FRF file holds function type 4 (frequency response function) "
               "and optionally 6 (coherence)",
               d->function_type, uff58::FunctionTypeName(d->function_type)));
  }
  return Status::Ok();
}

// Record 7, Format(3I10,3E13.5).
Status ParseRecord7(std::string_view line, int line_number, const Errors& errors, Dataset* d) {
  const std::vector<std::string_view> tokens = Tokens(line);
  const char* names[] = {"ordinate data type", "number of points",   "abscissa spacing",
                         "abscissa minimum",   "abscissa increment", "z-axis value"};
  if (tokens.size() < 5) {
    const int field = static_cast<int>(tokens.size()) + 1;
    return errors.Field(*d, 7, field, line_number, names[field - 1], "missing");
  }
  long ints[3];
  for (int f = 0; f < 3; ++f) {
    const std::optional<long> v = ParseInt(tokens[f]);
    if (!v) {
      return errors.Field(*d, 7, f + 1, line_number, names[f],
                          Quoted(tokens[f], "is not an integer"));
    }
    ints[f] = *v;
  }
  double reals[2];
  for (int f = 3; f < 5; ++f) {
    const std::optional<double> v = ParseReal(tokens[f]);
    if (!v || !std::isfinite(*v)) {
      return errors.Field(*d, 7, f + 1, line_number, names[f],
                          Quoted(tokens[f], "is not a finite number"));
    }
    reals[f - 3] = *v;
  }
  d->ordinate_type = static_cast<int>(ints[0]);
  d->points = ints[1];
  d->even = ints[2] == 1;
  d->x_min = reals[0];
  d->x_increment = reals[1];
  if (d->ordinate_type != 2 && d->ordinate_type != 4 && d->ordinate_type != 5 &&
      d->ordinate_type != 6) {
    return errors.Field(*d, 7, 1, line_number, names[0],
                        Format("%d is not one of 2, 4 (real single, double), 5, 6 (complex "
                               "single, double)",
                               d->ordinate_type));
  }
  if (d->function_type == 4 && !d->complex()) {
    return errors.Field(*d, 7, 1, line_number, names[0],
                        Format("%d is real; a frequency response function needs complex values "
                               "(5 or 6)",
                               d->ordinate_type));
  }
  if (d->points < 1 || d->points > 100'000'000) {
    return errors.Field(*d, 7, 2, line_number, names[1],
                        Format("%ld is not in [1, 1e8]", d->points));
  }
  if (ints[2] != 0 && ints[2] != 1) {
    return errors.Field(*d, 7, 3, line_number, names[2],
                        Format("%ld is neither 0 (uneven) nor 1 (even)", ints[2]));
  }
  if (d->even && !(d->x_increment > 0)) {
    return errors.Field(*d, 7, 5, line_number, names[4], "must be positive for evenly spaced data");
  }
  return Status::Ok();
}

// Records 8-11, Format(I10,3I5,2(1X,20A1)): specific data type, unit exponents, label, units.
struct AxisRecord {
  int data_type = 0;
  std::string units;
};
StatusOr<AxisRecord> ParseAxisRecord(std::string_view line, int record, int line_number,
                                     const Errors& errors, const Dataset& d) {
  AxisRecord axis;
  const std::string_view type_text = Columns(line, 0, 10);
  const std::optional<long> type = ParseInt(type_text);
  if (!type) {
    return errors.Field(d, record, 1, line_number, "specific data type",
                        Quoted(type_text, "is not an integer"));
  }
  axis.data_type = static_cast<int>(*type);
  std::string units(Columns(line, 47, 20));
  if (units == "NONE") units.clear();
  axis.units = units;
  return axis;
}

// "point 18, real part": what value `index` of record 12 is.
std::string ValueName(const Dataset& d, std::size_t index) {
  const int per = d.values_per_point();
  const int j = static_cast<int>(index % per) + (d.even ? 1 : 0);
  const char* part = j == 0         ? "abscissa"
                     : !d.complex() ? "value"
                     : j == 1       ? "real part"
                                    : "imaginary part";
  return Format("point %zu, %s", index / per + 1, part);
}

Status CheckFiniteValue(const Dataset& d, const Errors& errors, std::size_t index, double v,
                        int line) {
  if (std::isfinite(v)) return Status::Ok();
  return errors.At(
      d, "record12", line,
      Format("record 12, %s: %g is not a finite number", ValueName(d, index).c_str(), v));
}

// Splits record 12's numbers into abscissa and ordinate.
void StoreValues(const std::vector<double>& values, Dataset* d) {
  const int per = d->values_per_point();
  d->x.resize(d->points);
  d->y.resize(d->points);
  for (long k = 0; k < d->points; ++k) {
    const double* v = values.data() + k * per;
    d->x[k] = d->even ? d->x_min + static_cast<double>(k) * d->x_increment : v[0];
    const double* y = v + (d->even ? 0 : 1);
    d->y[k] = d->complex() ? Complex(y[0], y[1]) : Complex(y[0], 0.0);
  }
}

// Record 12 as ASCII: numbers up to the closing "-1" line.
Status ReadAsciiValues(Cursor* cursor, const Errors& errors, std::vector<double>* values,
                       const Dataset& d) {
  const std::size_t expected = static_cast<std::size_t>(d.points) * d.values_per_point();
  values->reserve(expected);
  for (;;) {
    const std::optional<std::string_view> line = cursor->NextLine();
    if (!line) return errors.Truncated(d, 12, cursor->line());
    if (IsDelimiter(*line)) break;
    for (std::string_view token : Tokens(*line)) {
      const std::optional<double> v = ParseReal(token);
      // A file cut in the middle of a number is a truncated file, not a bad number.
      if (!v && cursor->AtEnd()) return errors.Truncated(d, 12, cursor->line());
      if (!v) {
        return errors.At(
            d, "record12", cursor->line(),
            Format("record 12, %s: '%.*s' is not a number", ValueName(d, values->size()).c_str(),
                   static_cast<int>(token.size()), token.data()));
      }
      if (Status s = CheckFiniteValue(d, errors, values->size(), *v, cursor->line()); !s.ok())
        return s;
      values->push_back(*v);
    }
  }
  if (values->size() != expected) {
    return errors.At(
        d, "record12", cursor->line(),
        Format("record 12 has %zu values; record 7 field 2 says %ld points, i.e. %zu values for "
               "this ordinate type and spacing",
               values->size(), d.points, expected));
  }
  return Status::Ok();
}

// Record 12 of a 58b: `bytes` binary bytes after the ASCII records, then the "-1" line.
Status ReadBinaryValues(Cursor* cursor, const Errors& errors, const uff58::BinaryHeader& header,
                        std::vector<double>* values, const Dataset& d) {
  const bool single = d.ordinate_type == 2 || d.ordinate_type == 5;
  const std::size_t size = single ? 4 : 8;
  const std::size_t count = static_cast<std::size_t>(d.points) * d.values_per_point();
  if (static_cast<std::size_t>(header.bytes) != count * size) {
    return errors.At(d, "header.field4", d.line,
                     Format("58b header field 4 (number of binary bytes) is %lld; %ld points of "
                            "this ordinate type and spacing take %zu bytes",
                            static_cast<long long>(header.bytes), d.points, count * size));
  }
  const std::optional<std::string_view> block = cursor->Bytes(header.bytes);
  if (!block) return errors.Truncated(d, 12, cursor->line());
  const bool swap = (header.byte_order == 2) != (std::endian::native == std::endian::big);
  values->resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    unsigned char raw[8];
    std::memcpy(raw, block->data() + i * size, size);
    if (swap) std::reverse(raw, raw + size);
    if (single) {
      float f;
      std::memcpy(&f, raw, 4);
      (*values)[i] = f;
    } else {
      std::memcpy(&(*values)[i], raw, 8);
    }
    if (Status s = CheckFiniteValue(d, errors, i, (*values)[i], cursor->line()); !s.ok()) return s;
  }
  cursor->SkipLineBreak();
  const std::optional<std::string_view> end = cursor->NextLine();
  if (!end) return errors.Truncated(d, 12, cursor->line());
  if (!IsDelimiter(*end)) {
    return errors.At(d, "record12", cursor->line(),
                     "the binary block is not followed by the closing -1 line (its length does "
                     "not match header field 4?)");
  }
  return Status::Ok();
}

// One dataset 58 after its identifier line; `binary` is the 58b header, if any.
StatusOr<Dataset> ParseDataset(Cursor* cursor, const Errors& errors, int index, int line,
                               const std::optional<uff58::BinaryHeader>& binary) {
  Dataset d;
  d.index = index;
  d.line = line;
  std::string_view records[12];
  for (int r = 1; r <= 11; ++r) {
    const std::optional<std::string_view> text = cursor->NextLine();
    if (!text || IsDelimiter(*text)) return errors.Truncated(d, r, cursor->line());
    records[r] = *text;
    const int at = cursor->line();
    if (r == 6) {
      if (Status s = ParseRecord6(*text, at, errors, &d); !s.ok()) return s;
    } else if (r == 7) {
      if (Status s = ParseRecord7(*text, at, errors, &d); !s.ok()) return s;
    } else if (r >= 8) {
      StatusOr<AxisRecord> axis = ParseAxisRecord(*text, r, at, errors, d);
      if (!axis.ok()) return axis.status();
      if (r == 8) {
        d.abscissa_data_type = axis->data_type;
        d.abscissa_units = axis->units;
      } else if (r == 9) {
        d.numerator_units = axis->units;
      } else if (r == 10) {
        d.denominator_units = axis->units;
      }
    }
  }
  std::vector<double> values;
  if (binary) {
    if (Status s = ReadBinaryValues(cursor, errors, *binary, &values, d); !s.ok()) return s;
  } else {
    if (Status s = ReadAsciiValues(cursor, errors, &values, d); !s.ok()) return s;
  }
  StoreValues(values, &d);
  return d;
}

// The 58b identifier line: "    58b     1     2          11        4000     0 ...".
StatusOr<uff58::BinaryHeader> ParseBinaryHeader(std::string_view line, const Errors& errors,
                                                const Dataset& d) {
  const std::vector<std::string_view> tokens = Tokens(line.substr(line.find('b') + 1));
  const char* names[] = {"byte ordering", "floating-point format", "number of ASCII lines",
                         "number of binary bytes"};
  long fields[4];
  for (int f = 0; f < 4; ++f) {
    const std::optional<long> v =
        f < static_cast<int>(tokens.size()) ? ParseInt(tokens[f]) : std::nullopt;
    if (!v) {
      return errors.At(
          d, Format("header.field%d", f + 1), d.line,
          Format("58b header field %d (%s): missing or not an integer", f + 1, names[f]));
    }
    fields[f] = *v;
  }
  uff58::BinaryHeader header{static_cast<int>(fields[0]), static_cast<int>(fields[1]),
                             static_cast<int>(fields[2]), fields[3]};
  if (header.byte_order != 1 && header.byte_order != 2) {
    return errors.At(d, "header.field1", d.line,
                     Format("58b header field 1 (byte ordering): %d is neither 1 (little "
                            "endian) nor 2 (big endian)",
                            header.byte_order));
  }
  if (header.float_format != 2) {
    return errors.At(d, "header.field2", d.line,
                     Format("58b header field 2 (floating-point format): %d; only 2 (IEEE 754) "
                            "is read",
                            header.float_format));
  }
  if (header.ascii_lines != 11) {
    return errors.At(
        d, "header.field3", d.line,
        Format("58b header field 3 (number of ASCII lines): %d, expected 11", header.ascii_lines));
  }
  if (header.bytes < 0) {
    return errors.At(d, "header.field4", d.line, "58b header field 4 is negative");
  }
  return header;
}

// Every dataset 58 of the file; other datasets are skipped.
StatusOr<std::vector<Dataset>> ParseDatasets(std::string_view bytes, const Errors& errors) {
  std::vector<Dataset> datasets;
  Cursor cursor(bytes);
  while (const std::optional<std::string_view> line = cursor.NextLine()) {
    if (!IsDelimiter(*line)) continue;
    const std::optional<std::string_view> id = cursor.NextLine();
    if (!id) break;
    // The identifier is I6, right-justified; 58b has the 'b' in column 7.
    const std::string_view number = Trim(id->substr(0, std::min<std::size_t>(6, id->size())));
    const bool binary_flag = id->size() > 6 && (((*id)[6]) == 'b' || (*id)[6] == 'B');
    const bool is_58b = number == "58" && binary_flag, is_58 = number == "58" && !binary_flag;
    if (!is_58 && !is_58b) {
      // Skip to this dataset's closing -1.
      while (const std::optional<std::string_view> skip = cursor.NextLine()) {
        if (IsDelimiter(*skip)) break;
      }
      continue;
    }
    Dataset placeholder;
    placeholder.index = static_cast<int>(datasets.size()) + 1;
    placeholder.line = cursor.line();
    std::optional<uff58::BinaryHeader> binary;
    if (is_58b) {
      StatusOr<uff58::BinaryHeader> header = ParseBinaryHeader(*id, errors, placeholder);
      if (!header.ok()) return header.status();
      binary = *header;
    }
    StatusOr<Dataset> d =
        ParseDataset(&cursor, errors, placeholder.index, placeholder.line, binary);
    if (!d.ok()) return d.status();
    datasets.push_back(std::move(*d));
  }
  if (datasets.empty()) {
    return errors.File("dataset58", "no dataset 58 (function at nodal DOF) in the file");
  }
  return datasets;
}

}  // namespace

StatusOr<Frf> ParseUff58(std::string_view bytes, std::string_view source_name) {
  const Errors errors(source_name);
  StatusOr<std::vector<Dataset>> datasets = ParseDatasets(bytes, errors);
  if (!datasets.ok()) return datasets.status();
  return uff58::Assemble(*datasets, errors);
}

StatusOr<Frf> ReadUff58(const std::string& path) {
  internal::MappedText text;
  if (Status s = text.Open(path); !s.ok()) return s;
  return ParseUff58(text.text(), path);
}

}  // namespace servotune::frf
