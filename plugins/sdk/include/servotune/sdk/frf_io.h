// FRF data as CSV (DESIGN.md §2):
//
//   freq_hz,<out>_<in>_re,<out>_<in>_im,...
//   100,2.29,-0.098,...
//
// one line per grid point, f in Hz, each complex entry as a _re/_im column pair. The reader takes
// the generic form: a freq_hz column followed by complex channels <name>_re / <name>_im (in any
// order, each name with both parts). Blank lines and lines starting with '#' are skipped; CRLF is
// accepted. Errors name the file, line and column: "frf.csv:17: column 'y1_u2_im': 'abc' is not a
// number".
//
// The sample time is not part of the CSV form: pass it to ReadFrfCsv (0 = continuous-time data).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <string_view>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::frf {

// A CSV file's complex channels, e.g. the HDD benchmark's gp, gv and d.
struct CsvChannels {
  Eigen::ArrayXd freq_hz;               // K, strictly increasing, > 0 [Hz]
  std::vector<std::string> names;       // channel names without _re/_im, in header order
  std::vector<Eigen::ArrayXcd> values;  // one K-vector per name

  // The channel called name, or nullptr.
  const Eigen::ArrayXcd* Find(std::string_view name) const;
};

// Reads the channels of a CSV file (checks every number is finite, the grid positive and strictly
// increasing, every row complete). source_name is used in messages in place of a path.
StatusOr<CsvChannels> ReadComplexCsv(const std::string& path);
StatusOr<CsvChannels> ParseComplexCsv(std::string_view text, std::string_view source_name);

// An outputs x inputs FRF from channels named <out>_<in>: outputs and inputs are the distinct <out>
// and <in> tokens in order of first appearance, or in numeric order when they are all positive
// integers (the names are then left empty when they are exactly 1..n). Names are split at the last
// '_' (input names carry no '_'), or at the first where that alone gives a complete matrix. Every
// (out, in) pair must be present. A file with one channel whose name has no '_' ("gp") gives a
// 1x1 FRF called by that name. The result is validated.
StatusOr<Frf> FrfFromChannels(const CsvChannels& channels, double sample_time_s = 0.0);
// One channel as a 1x1 FRF named after it (e.g. "gp" of the HDD data).
StatusOr<Frf> ChannelFrf(const CsvChannels& channels, std::string_view name,
                         double sample_time_s = 0.0);

// ReadComplexCsv + FrfFromChannels.
StatusOr<Frf> ReadFrfCsv(const std::string& path, double sample_time_s = 0.0);
StatusOr<Frf> ParseFrfCsv(std::string_view text, std::string_view source_name,
                          double sample_time_s = 0.0);

// Writes the FRF (validated first) in the form above, entry columns in row-major order
// (o * inputs + i), with each double as the shortest text that reads back to the same double.
// Channel names are <output_name>_<input_name>, or 1-based indices when there are no names;
// names must be non-empty, unique and free of ',', '"' and line breaks, and input names free of '_'
// so the file reads back to the same matrix. Name, sample time and coherence are not written.
Status WriteFrfCsv(const std::string& path, const Frf& frf);
StatusOr<std::string> FrfCsvText(const Frf& frf);

}  // namespace servotune::frf
