// FRF data in MATLAB .mat files (v5 and v7.3, through libmatio).
//
// Layouts read:
//  - an frd's data: a struct with fields ResponseData (outputs x inputs x points, complex) and
//    Frequency (points), optionally FrequencyUnit ('rad/s' when absent, as MATLAB's frd default
//    'rad/TimeUnit'; also 'Hz', 'kHz', 'rpm', 'cycles/TimeUnit'), Ts (0 or absent: continuous
//    time; > 0: the sample time [s]), OutputName / InputName and OutputUnit / InputUnit (cell
//    arrays of char). The same fields as top-level variables work too.
//  - plain arrays: a response (outputs x inputs x points, or a vector of points for a SISO
//    response) and a frequency vector, in Hz unless told otherwise.
// Which variables: `variable` empty finds the frd layout (top-level ResponseData and Frequency,
// or the one struct with those fields); "NAME" is a struct in the frd layout; "RESPONSE,FREQUENCY"
// names plain arrays. Errors name the variable and the element in MATLAB's 1-based indexing
// ("sys.ResponseData(2,3,17)") and list the file's variables when the layout is not found.
//
// Writing: one struct (default name "frd") in the frd layout with FrequencyUnit 'Hz', Ts and the
// names and units, as v5 or v7.3.
#pragma once

#include <string>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::formats {

struct MatReadOptions {
  std::string variable;        // "", "NAME" or "RESPONSE,FREQUENCY"
  std::string frequency_unit;  // "": the layout's (frd: FrequencyUnit or rad/s; plain: Hz)
};

StatusOr<frf::Frf> ReadMatFrf(const std::string& path, const MatReadOptions& options = {});

enum class MatVersion { kV5, kV73 };

struct MatWriteOptions {
  MatVersion version = MatVersion::kV5;
  std::string variable = "frd";
};

Status WriteMatFrf(const std::string& path, const frf::Frf& frf,
                   const MatWriteOptions& options = {});

}  // namespace servotune::formats
