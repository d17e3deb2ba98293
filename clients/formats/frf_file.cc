// The FRF file formats behind one read and one write (frf_file.h).
#include "servotune/formats/frf_file.h"

#include <fstream>
#include <optional>

#include "servotune/formats/message_file.h"
#include "servotune/sdk/frf_io.h"
#include "servotune/sdk/frf_uff58.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/common.pb.h"

namespace servotune::formats {
namespace {

struct NamedFormat {
  const char* name;
  FrfFormat format;
};
constexpr NamedFormat kNames[] = {
    {"json", FrfFormat::kJson},  {"pb", FrfFormat::kProtoBinary},   {"csv", FrfFormat::kCsv},
    {"uff", FrfFormat::kUff},    {"uff58b", FrfFormat::kUffBinary}, {"mat", FrfFormat::kMat},
    {"mat73", FrfFormat::kMat73}};

std::string Extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::optional<FrfFormat> FormatOfExtension(const std::string& ext) {
  if (ext == "json") return FrfFormat::kJson;
  if (ext == "pb" || ext == "binpb") return FrfFormat::kProtoBinary;
  if (ext == "csv") return FrfFormat::kCsv;
  if (ext == "uff" || ext == "unv" || ext == "uf" || ext == "58") return FrfFormat::kUff;
  if (ext == "mat") return FrfFormat::kMat;
  return std::nullopt;
}

// The first bytes of the file: JSON, a MAT header, a UFF delimiter line or a CSV header.
StatusOr<FrfFormat> FormatOfContent(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument("", "cannot open '" + path + "'");
  std::string head(128, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head.rfind("MATLAB", 0) == 0) return FrfFormat::kMat;
  const std::size_t first = head.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && head[first] == '{') return FrfFormat::kJson;
  if (head.compare(first == std::string::npos ? 0 : first, 2, "-1") == 0) return FrfFormat::kUff;
  if (head.rfind("freq_hz", 0) == 0) return FrfFormat::kCsv;
  return InvalidArgument("", "'" + path +
                                 "': the format is not known from the name or the "
                                 "content; use .json, .pb, .csv, .uff or .mat");
}

}  // namespace

const char* FrfFormatName(FrfFormat format) {
  for (const NamedFormat& n : kNames) {
    if (n.format == format) return n.name;
  }
  return "?";
}

StatusOr<FrfFormat> FrfFormatFromName(std::string_view name, const std::string& field) {
  for (const NamedFormat& n : kNames) {
    if (name == n.name) return n.format;
  }
  std::string message = "'";
  message.append(name);
  message += "' is not a format (json, pb, csv, uff, uff58b, mat, mat73)";
  return InvalidArgument(field, message);
}

StatusOr<FrfFormat> DetectFrfFormat(const std::string& path) {
  if (std::optional<FrfFormat> f = FormatOfExtension(Extension(path))) return *f;
  return FormatOfContent(path);
}

StatusOr<FrfFormat> FrfFormatForOutput(const std::string& path) {
  if (std::optional<FrfFormat> f = FormatOfExtension(Extension(path))) return *f;
  return InvalidArgument("--to", "'" + path + "' has no known extension; give --to");
}

StatusOr<frf::Frf> ReadFrfFile(const std::string& path, const FrfReadOptions& options) {
  StatusOr<FrfFormat> format = DetectFrfFormat(path);
  if (!format.ok()) return format.status();
  switch (*format) {
    case FrfFormat::kCsv:
      return frf::ReadFrfCsv(path);
    case FrfFormat::kUff:
    case FrfFormat::kUffBinary:
      return frf::ReadUff58(path);
    case FrfFormat::kMat:
    case FrfFormat::kMat73:
      return ReadMatFrf(path, options.mat);
    case FrfFormat::kJson:
    case FrfFormat::kProtoBinary: {
      v1::FrequencyResponse proto;
      if (Status s = ReadMessageFile(path, &proto); !s.ok()) return s;
      return frf::FromProto(proto);
    }
  }
  return Status(StatusCode::kInternal, "unhandled format");
}

Status WriteFrfFile(const std::string& path, const frf::Frf& frf, FrfFormat format,
                    const FrfWriteOptions& options) {
  switch (format) {
    case FrfFormat::kCsv:
      return frf::WriteFrfCsv(path, frf);
    case FrfFormat::kUff:
      return frf::WriteUff58(path, frf, frf::Uff58Encoding::kAscii);
    case FrfFormat::kUffBinary:
      return frf::WriteUff58(path, frf, frf::Uff58Encoding::kBinary);
    case FrfFormat::kMat:
    case FrfFormat::kMat73:
      return WriteMatFrf(
          path, frf,
          {format == FrfFormat::kMat73 ? MatVersion::kV73 : MatVersion::kV5, options.mat_variable});
    case FrfFormat::kJson:
    case FrfFormat::kProtoBinary: {
      if (Status s = frf::Validate(frf); !s.ok()) return s;
      v1::FrequencyResponse proto;
      frf::ToProto(frf, &proto);
      // The extension need not say it: --to decides.
      if (format == FrfFormat::kJson) return WriteJsonFile(path, proto);
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      if (!out || !proto.SerializeToOstream(&out) || !out.flush())
        return InvalidArgument("--out", "cannot write '" + path + "'");
      return Status::Ok();
    }
  }
  return Status(StatusCode::kInternal, "unhandled format");
}

}  // namespace servotune::formats
