// FRF data as Universal File Format dataset 58, "function at nodal DOF" (the SDRC/UC-SDRL
// specification), in its ASCII form and as the binary 58b variant that modal analysers export.
//
// A dataset 58 holds one function of one response DOF against one reference DOF. Records 1-5 are
// ID lines; record 6 says the function type (4 = frequency response function, 6 = coherence) and
// the response and reference node/direction; record 7 the ordinate data type (2/4 real single/
// double, 5/6 complex single/double), the number of points and the abscissa spacing (0 uneven:
// the abscissa is stored with every value, 1 even: minimum + k * increment); records 8-11 the
// abscissa, ordinate numerator, ordinate denominator and z axis (specific data type, unit
// exponents, axis label, axis units label); record 12 the values. In 58b, the identifier line
// carries "58b", the byte order (1 little, 2 big endian), the floating-point format (2 = IEEE
// 754), the number of ASCII lines that follow (11) and the number of binary bytes after them.
//
// Reading: every FRF dataset (function type 4) of a file becomes one entry of a MIMO FRF, outputs
// being the distinct response DOFs and inputs the distinct reference DOFs in order of first
// appearance, named "<node>:<direction>" ("101:+Z", or "101" for a scalar DOF). Coherence
// datasets (type 6) of the same DOF pairs become the FRF's coherence. Each output's unit is its
// records' ordinate numerator units label (record 9), each input's the denominator's (record 10).
// The abscissa must be frequency in Hz (or rad/s, converted); a point at 0 Hz is dropped (the FRF
// grid is positive). Other datasets (units, nodes, ...) are skipped. Every record must be
// complete, every value finite, every DOF pair present exactly once and on one grid; errors name
// the dataset, record and field ("dataset58[3].record7.field2") and the file line.
//
// Writing: one complex double dataset per entry (and per coherence entry), uneven abscissa. In
// ASCII the format prescribes E13.5 for the abscissa and E20.12 for values, so a round trip keeps
// frequencies to 6 significant digits and values to 13; 58b keeps every bit.
#pragma once

#include <string>
#include <string_view>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::frf {

enum class Uff58Encoding {
  kAscii,   // dataset 58
  kBinary,  // dataset 58b, little-endian IEEE 754 doubles
};

// Reads the FRF of a UFF file (ASCII, binary, or a mix of datasets); source_name names the file
// in messages. The FRF is continuous-time (UFF carries no sample time) and validated.
StatusOr<Frf> ParseUff58(std::string_view bytes, std::string_view source_name);
StatusOr<Frf> ReadUff58(const std::string& path);

// The file text of frf (validated first). Names of the form "<node>:<direction>" (direction 0-6
// with an optional sign, or +X .. -RZ) give the DOFs; other names give node numbers 1..n with a
// scalar direction. Units are written to records 9 and 10 ("NONE" when absent).
StatusOr<std::string> Uff58Text(const Frf& frf, Uff58Encoding encoding);
Status WriteUff58(const std::string& path, const Frf& frf, Uff58Encoding encoding);

}  // namespace servotune::frf
