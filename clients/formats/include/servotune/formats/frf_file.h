// FRF files in every form the CLI accepts (DESIGN.md §2), chosen by the file's extension or, when
// that says nothing, by its first bytes:
//   .json             protobuf JSON of servotune.v1.FrequencyResponse (the canonical form)
//   .pb .binpb        binary protobuf of the same message
//   .csv              freq_hz,<out>_<in>_re,<out>_<in>_im,... (frf_io.h)
//   .uff .unv .uf .58 Universal File Format dataset 58, ASCII or 58b (frf_uff58.h)
//   .mat              MATLAB v5 or v7.3 (mat_frf.h)
// Errors name the file and, inside it, the record, variable or field at fault.
#pragma once

#include <string>
#include <string_view>

#include "servotune/formats/mat_frf.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::formats {

enum class FrfFormat {
  kJson,
  kProtoBinary,
  kCsv,
  kUff,        // ASCII dataset 58
  kUffBinary,  // dataset 58b
  kMat,        // v5
  kMat73,
};

// "json", "pb", "csv", "uff", "uff58b", "mat", "mat73" (the names --to takes).
const char* FrfFormatName(FrfFormat format);
StatusOr<FrfFormat> FrfFormatFromName(std::string_view name, const std::string& field = "--to");

// The format of an existing file (extension first, then content; UFF and MAT files say for
// themselves whether they are binary / v7.3, which reading does not need to know).
StatusOr<FrfFormat> DetectFrfFormat(const std::string& path);
// The format a file of this name is written in (by its extension; .mat is v5).
StatusOr<FrfFormat> FrfFormatForOutput(const std::string& path);

struct FrfReadOptions {
  MatReadOptions mat;  // --var, --freq-unit
};

StatusOr<frf::Frf> ReadFrfFile(const std::string& path, const FrfReadOptions& options = {});

struct FrfWriteOptions {
  std::string mat_variable = "frd";
};

Status WriteFrfFile(const std::string& path, const frf::Frf& frf, FrfFormat format,
                    const FrfWriteOptions& options = {});

}  // namespace servotune::formats
