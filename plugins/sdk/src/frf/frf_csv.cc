// CSV FRF reader and writer (frf_io.h). The reader scans the text once: memchr for line and field
// ends, std::from_chars for numbers, each number stored straight into its place in the result.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_map>

#include "servotune/sdk/frf_io.h"
#include "servotune/sdk/text.h"
#include "servotune/sdk/text_file.h"

namespace servotune::frf {
namespace {

constexpr std::string_view kFreqColumn = "freq_hz";

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// Lines of the text with their 1-based numbers, skipping blank lines and '#' comments.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}

  std::optional<std::string_view> Next() {
    while (pos_ < text_.size()) {
      const char* begin = text_.data() + pos_;
      const void* newline = std::memchr(begin, '\n', text_.size() - pos_);
      const std::size_t length =
          newline ? static_cast<const char*>(newline) - begin : text_.size() - pos_;
      pos_ += length + 1;
      ++line_;
      std::string_view line(begin, length);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const std::string_view trimmed = Trim(line);
      if (trimmed.empty() || trimmed.front() == '#') continue;
      return line;
    }
    return std::nullopt;
  }
  int line() const { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(Trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

std::string_view Unquote(std::string_view s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

// The header's columns mapped to channels.
struct Header {
  std::vector<std::string> columns;  // every column name, freq_hz first
  std::vector<std::string> names;    // channel names
  std::vector<int> re_column, im_column;
};

StatusOr<Header> ParseHeader(std::string_view line, const std::string& where) {
  Header header;
  for (std::string_view field : SplitFields(line)) header.columns.emplace_back(Unquote(field));
  if (header.columns[0] != kFreqColumn)
    return InvalidArgument("", where + ": column 1 is '" + header.columns[0] + "', expected '" +
                                   std::string(kFreqColumn) + "'");
  std::unordered_map<std::string, int> channel_of;
  for (int c = 1; c < static_cast<int>(header.columns.size()); ++c) {
    const std::string& column = header.columns[c];
    const bool is_re = column.ends_with("_re"), is_im = column.ends_with("_im");
    if ((!is_re && !is_im) || column.size() <= 3)
      return InvalidArgument("", where + ": column " + std::to_string(c + 1) + " '" + column +
                                     "': expected a name <channel>_re or <channel>_im");
    const std::string name = column.substr(0, column.size() - 3);
    auto [it, added] = channel_of.try_emplace(name, static_cast<int>(header.names.size()));
    if (added) {
      header.names.push_back(name);
      header.re_column.push_back(-1);
      header.im_column.push_back(-1);
    }
    int& slot = is_re ? header.re_column[it->second] : header.im_column[it->second];
    if (slot >= 0)
      return InvalidArgument("", where + ": column " + std::to_string(c + 1) + " '" + column +
                                     "' appears twice (also column " + std::to_string(slot + 1) +
                                     ")");
    slot = c;
  }
  if (header.names.empty())
    return InvalidArgument("", where +
                                   ": no complex channels (expected <channel>_re,<channel>_im "
                                   "columns after freq_hz)");
  for (std::size_t ch = 0; ch < header.names.size(); ++ch) {
    const bool has_re = header.re_column[ch] >= 0;
    if (!has_re || header.im_column[ch] < 0) {
      const std::string present = header.names[ch] + (has_re ? "_re" : "_im");
      const std::string missing = header.names[ch] + (has_re ? "_im" : "_re");
      return InvalidArgument(
          "", where + ": column '" + present + "' has no matching column '" + missing + "'");
    }
  }
  return header;
}

// "'<field>' <reason>", built by appending (GCC 12 warns falsely on "'" + std::string(...)).
std::string FieldError(std::string_view field, std::string_view reason) {
  std::string error(1, '\'');
  error.append(field);
  error += "' ";
  error.append(reason);
  return error;
}

// Parses a whole field as a finite double; "+1.5" is accepted, surrounding blanks were trimmed.
std::optional<std::string> ParseNumber(std::string_view field, double* x) {
  std::string_view digits = field;
  if (digits.size() > 1 && digits.front() == '+') digits.remove_prefix(1);
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, *x);
  if (ec == std::errc::result_out_of_range) return FieldError(field, "is out of range");
  if (ec != std::errc() || ptr != end) return FieldError(field, "is not a number");
  if (!std::isfinite(*x)) return FieldError(field, "is not finite");
  return std::nullopt;
}

}  // namespace

const Eigen::ArrayXcd* CsvChannels::Find(std::string_view name) const {
  for (std::size_t ch = 0; ch < names.size(); ++ch)
    if (names[ch] == name) return &values[ch];
  return nullptr;
}

StatusOr<CsvChannels> ParseComplexCsv(std::string_view text, std::string_view source_name) {
  const std::string source(source_name);
  LineReader lines(text);
  const std::optional<std::string_view> header_line = lines.Next();
  if (!header_line) return InvalidArgument("", source + ": empty file (no header line)");
  StatusOr<Header> parsed_header =
      ParseHeader(*header_line, source + ":" + std::to_string(lines.line()));
  if (!parsed_header.ok()) return parsed_header.status();
  const Header& header = *parsed_header;
  const int columns = static_cast<int>(header.columns.size());

  // Each number goes straight to its place: column c to destination[c] + stride[c] * row, where
  // a channel's re/im are the two doubles of its std::complex elements. The line count bounds the
  // row count (the header's newline makes up for a last row without one); the arrays are trimmed
  // at the end when blank or comment lines were skipped.
  const Eigen::Index max_rows = std::count(text.begin(), text.end(), '\n');
  CsvChannels channels;
  channels.names = header.names;
  channels.freq_hz.resize(max_rows);
  channels.values.assign(header.names.size(), Eigen::ArrayXcd(max_rows));
  std::vector<double*> destination(columns);
  std::vector<int> stride(columns, 2);
  destination[0] = channels.freq_hz.data();
  stride[0] = 1;
  for (std::size_t ch = 0; ch < header.names.size(); ++ch) {
    double* parts = reinterpret_cast<double*>(channels.values[ch].data());
    destination[header.re_column[ch]] = parts;
    destination[header.im_column[ch]] = parts + 1;
  }
  int rows = 0;
  double previous_freq = 0.0;
  while (const std::optional<std::string_view> line = lines.Next()) {
    // "<source>:<line>", built only for an error message.
    const auto where = [&] { return source + ":" + std::to_string(lines.line()); };
    std::size_t start = 0;
    for (int c = 0; c < columns; ++c) {
      const std::size_t comma = line->find(',', start);
      const bool last = c + 1 == columns;
      if (comma == std::string_view::npos && !last)
        return InvalidArgument("", where() + ": " + std::to_string(c + 1) + " fields, expected " +
                                       std::to_string(columns) + " as in the header");
      if (comma != std::string_view::npos && last) {
        const int fields = 1 + static_cast<int>(std::count(line->begin(), line->end(), ','));
        return InvalidArgument("", where() + ": " + std::to_string(fields) + " fields, expected " +
                                       std::to_string(columns) + " as in the header");
      }
      const std::string_view field = Trim(line->substr(start, comma - start));
      double x = 0.0;
      if (std::optional<std::string> error = ParseNumber(field, &x))
        return InvalidArgument("", where() + ": column '" + header.columns[c] + "': " + *error);
      if (c == 0) {
        if (!(x > 0.0))
          return InvalidArgument("",
                                 where() + ": column 'freq_hz': " + Number(x) + " is not positive");
        if (rows > 0 && !(x > previous_freq))
          return InvalidArgument("", where() + ": column 'freq_hz': " + Number(x) +
                                         " is not greater than the previous " +
                                         Number(previous_freq));
        previous_freq = x;
      }
      destination[c][static_cast<std::ptrdiff_t>(stride[c]) * rows] = x;
      start = comma + 1;
    }
    ++rows;
  }
  if (rows == 0) return InvalidArgument("", source + ": no data rows after the header");

  if (rows < max_rows) {
    channels.freq_hz.conservativeResize(rows);
    for (Eigen::ArrayXcd& v : channels.values) v.conservativeResize(rows);
  }
  return channels;
}

StatusOr<CsvChannels> ReadComplexCsv(const std::string& path) {
  servotune::internal::MappedText file;
  if (Status s = file.Open(path); !s.ok()) return s;
  return ParseComplexCsv(file.text(), path);
}

namespace {

// Channel names split into (out, in) by one rule; outputs and inputs in order of first appearance.
struct MatrixLayout {
  std::vector<std::string> outputs, inputs;
  std::vector<std::pair<int, int>> entry;  // per channel
  std::string error;                       // empty when the split gives a complete matrix
};

int IndexOf(std::vector<std::string>* tokens, const std::string& token) {
  auto it = std::find(tokens->begin(), tokens->end(), token);
  if (it != tokens->end()) return static_cast<int>(it - tokens->begin());
  tokens->push_back(token);
  return static_cast<int>(tokens->size()) - 1;
}

MatrixLayout SplitChannels(const std::vector<std::string>& names, bool at_last_underscore) {
  MatrixLayout layout;
  for (const std::string& name : names) {
    const std::size_t split = at_last_underscore ? name.rfind('_') : name.find('_');
    if (split == std::string::npos || split == 0 || split + 1 == name.size()) {
      layout.error = "channel '" + name + "' (columns '" + name + "_re', '" + name +
                     "_im') is not named <out>_<in>; read files of named channels with "
                     "ReadComplexCsv";
      return layout;
    }
    const int o = IndexOf(&layout.outputs, name.substr(0, split));
    const int i = IndexOf(&layout.inputs, name.substr(split + 1));
    layout.entry.emplace_back(o, i);
  }
  const std::size_t needed = layout.outputs.size() * layout.inputs.size();
  if (names.size() != needed) {
    // Channel names are unique, so each (out, in) appears once: some pair is missing.
    std::vector<bool> present(needed, false);
    for (auto [o, i] : layout.entry) present[o * layout.inputs.size() + i] = true;
    const std::size_t first_missing =
        std::find(present.begin(), present.end(), false) - present.begin();
    const std::string& out = layout.outputs[first_missing / layout.inputs.size()];
    const std::string& in = layout.inputs[first_missing % layout.inputs.size()];
    layout.error = "entry (" + out + ", " + in + ") of the " +
                   std::to_string(layout.outputs.size()) + " x " +
                   std::to_string(layout.inputs.size()) + " matrix has no columns '" + out + "_" +
                   in + "_re', '" + out + "_" + in + "_im'";
  }
  return layout;
}

// Names "1".."n" in order carry no information beyond the index: leave them out.
std::vector<std::string> NamesUnlessIndices(std::vector<std::string> tokens) {
  for (std::size_t k = 0; k < tokens.size(); ++k)
    if (tokens[k] != std::to_string(k + 1)) return tokens;
  return {};
}

}  // namespace

StatusOr<Frf> ChannelFrf(const CsvChannels& channels, std::string_view name, double sample_time_s) {
  const Eigen::ArrayXcd* values = channels.Find(name);
  if (values == nullptr) return InvalidArgument("", "no channel '" + std::string(name) + "'");
  Frf frf(channels.freq_hz, 1, 1);
  frf.values.col(0) = *values;
  frf.name = std::string(name);
  frf.sample_time_s = sample_time_s;
  if (Status s = Validate(frf); !s.ok()) return s;
  return frf;
}

StatusOr<Frf> FrfFromChannels(const CsvChannels& channels, double sample_time_s) {
  if (channels.names.size() == 1 && channels.names[0].find('_') == std::string::npos)
    return ChannelFrf(channels, channels.names[0], sample_time_s);
  MatrixLayout layout = SplitChannels(channels.names, /*at_last_underscore=*/true);
  if (!layout.error.empty()) {
    MatrixLayout at_first = SplitChannels(channels.names, /*at_last_underscore=*/false);
    if (!at_first.error.empty()) return InvalidArgument("", layout.error);
    layout = std::move(at_first);
  }
  Frf frf(channels.freq_hz, static_cast<int>(layout.outputs.size()),
          static_cast<int>(layout.inputs.size()));
  for (std::size_t ch = 0; ch < channels.names.size(); ++ch) {
    const auto [o, i] = layout.entry[ch];
    frf.entry(o, i) = channels.values[ch];
  }
  frf.output_names = NamesUnlessIndices(std::move(layout.outputs));
  frf.input_names = NamesUnlessIndices(std::move(layout.inputs));
  frf.sample_time_s = sample_time_s;
  if (Status s = Validate(frf); !s.ok()) return s;
  return frf;
}

StatusOr<Frf> ParseFrfCsv(std::string_view text, std::string_view source_name,
                          double sample_time_s) {
  StatusOr<CsvChannels> channels = ParseComplexCsv(text, source_name);
  if (!channels.ok()) return channels.status();
  StatusOr<Frf> frf = FrfFromChannels(*channels, sample_time_s);
  if (!frf.ok())
    return StatusAt(frf.status().code(), frf.status().field(),
                    std::string(source_name) + ": " + frf.status().message());
  return frf;
}

StatusOr<Frf> ReadFrfCsv(const std::string& path, double sample_time_s) {
  servotune::internal::MappedText file;
  if (Status s = file.Open(path); !s.ok()) return s;
  return ParseFrfCsv(file.text(), path, sample_time_s);
}

namespace {

// The names a side of the matrix is written with, checked so the file reads back the same.
StatusOr<std::vector<std::string>> ColumnNames(const std::vector<std::string>& given, int count,
                                               const char* field, bool is_input) {
  std::vector<std::string> names;
  for (int k = 0; k < count; ++k) names.push_back(given.empty() ? std::to_string(k + 1) : given[k]);
  for (int k = 0; k < count; ++k) {
    const std::string& name = names[k];
    const std::string at = std::string(field) + "[" + std::to_string(k) + "]";
    if (name.empty() || Trim(name) != name)
      return InvalidArgument(at, "'" + name + "' is empty or has leading/trailing blanks");
    if (name.find_first_of(",\"\r\n") != std::string::npos)
      return InvalidArgument(at, "'" + name + "' holds a comma, quote or line break");
    if (is_input && name.find('_') != std::string::npos)
      return InvalidArgument(at, "'" + name + "' holds '_', which splits <out>_<in> in CSV");
    for (int j = 0; j < k; ++j)
      if (names[j] == name) return InvalidArgument(at, "'" + name + "' is used twice");
  }
  return names;
}

}  // namespace

StatusOr<std::string> FrfCsvText(const Frf& frf) {
  if (Status s = Validate(frf); !s.ok()) return s;
  StatusOr<std::vector<std::string>> outputs =
      ColumnNames(frf.output_names, frf.outputs, "output_names", false);
  if (!outputs.ok()) return outputs.status();
  StatusOr<std::vector<std::string>> inputs =
      ColumnNames(frf.input_names, frf.inputs, "input_names", true);
  if (!inputs.ok()) return inputs.status();

  std::string text(kFreqColumn);
  for (int o = 0; o < frf.outputs; ++o)
    for (int i = 0; i < frf.inputs; ++i) {
      const std::string channel = (*outputs)[o] + "_" + (*inputs)[i];
      text += "," + channel + "_re," + channel + "_im";
    }
  text += '\n';
  // At most 24 characters a number (shortest round-trip form) plus the comma.
  text.reserve(text.size() + frf.points() * (1 + 2 * frf.values.cols()) * 25);
  for (int k = 0; k < frf.points(); ++k) {
    AppendNumber(frf.freq_hz[k], &text);
    for (Eigen::Index c = 0; c < frf.values.cols(); ++c) {
      text += ',';
      AppendNumber(frf.values(k, c).real(), &text);
      text += ',';
      AppendNumber(frf.values(k, c).imag(), &text);
    }
    text += '\n';
  }
  return text;
}

Status WriteFrfCsv(const std::string& path, const Frf& frf) {
  StatusOr<std::string> text = FrfCsvText(frf);
  if (!text.ok()) return text.status();
  return servotune::internal::WriteTextFile(path, *text);
}

}  // namespace servotune::frf
