// .mat FRF writer (mat_frf.h): one struct in an frd's layout, v5 or v7.3.
#include <vector>

#include "matio_handles.h"
#include "servotune/formats/mat_frf.h"

namespace servotune::formats {
namespace {

matvar_t* CharVar(const char* name, const std::string& text) {
  size_t dims[2] = {1, text.size()};
  return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), 0);
}

matvar_t* TextCell(const char* name, const std::vector<std::string>& texts) {
  size_t dims[2] = {texts.size(), 1};
  matvar_t* cell = Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0);
  for (size_t i = 0; i < texts.size(); ++i)
    Mat_VarSetCell(cell, static_cast<int>(i), CharVar(nullptr, texts[i]));
  return cell;
}

matvar_t* DoubleVar(const char* name, std::vector<size_t> dims, std::vector<double>& re,
                    std::vector<double>* im) {
  if (im == nullptr) {
    return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, static_cast<int>(dims.size()),
                         dims.data(), re.data(), 0);
  }
  mat_complex_split_t z{re.data(), im->data()};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, static_cast<int>(dims.size()), dims.data(),
                       &z, MAT_F_COMPLEX);
}

}  // namespace

Status WriteMatFrf(const std::string& path, const frf::Frf& frf, const MatWriteOptions& options) {
  if (Status s = frf::Validate(frf); !s.ok()) return s;
  matio::CaptureLog();
  matio::File mat(Mat_CreateVer(path.c_str(), nullptr,
                                options.version == MatVersion::kV73 ? MAT_FT_MAT73 : MAT_FT_MAT5));
  if (!mat)
    return InvalidArgument("--out", "cannot create '" + path + "': " + matio::LastMessage());

  const size_t ny = static_cast<size_t>(frf.outputs), nu = static_cast<size_t>(frf.inputs);
  const size_t nf = static_cast<size_t>(frf.points());
  std::vector<const char*> fields = {"ResponseData", "Frequency", "FrequencyUnit", "Ts"};
  const std::pair<const char*, const std::vector<std::string>*> texts[] = {
      {"OutputName", &frf.output_names},
      {"InputName", &frf.input_names},
      {"OutputUnit", &frf.output_units},
      {"InputUnit", &frf.input_units}};
  for (const auto& [name, list] : texts) {
    if (!list->empty()) fields.push_back(name);
  }
  fields.push_back(nullptr);  // the list's end
  size_t one[2] = {1, 1};
  matio::Var record(Mat_VarCreateStruct2(options.variable.c_str(), 2, one, fields.data()));
  if (!record) return InvalidArgument("--var", "'" + options.variable + "' is not a usable name");

  // ResponseData(o, i, k) column-major: o + ny * (i + nu * k).
  std::vector<double> re(ny * nu * nf), im(ny * nu * nf);
  for (size_t k = 0; k < nf; ++k)
    for (size_t i = 0; i < nu; ++i)
      for (size_t o = 0; o < ny; ++o) {
        const frf::Complex v = frf.values(static_cast<Eigen::Index>(k),
                                          frf.column(static_cast<int>(o), static_cast<int>(i)));
        re[o + ny * (i + nu * k)] = v.real();
        im[o + ny * (i + nu * k)] = v.imag();
      }
  std::vector<double> freq(frf.freq_hz.data(), frf.freq_hz.data() + nf);
  std::vector<double> ts = {frf.sample_time_s};
  Mat_VarSetStructFieldByName(record.get(), "ResponseData", 0,
                              DoubleVar("ResponseData", {ny, nu, nf}, re, &im));
  Mat_VarSetStructFieldByName(record.get(), "Frequency", 0,
                              DoubleVar("Frequency", {nf, 1}, freq, nullptr));
  Mat_VarSetStructFieldByName(record.get(), "FrequencyUnit", 0, CharVar("FrequencyUnit", "Hz"));
  Mat_VarSetStructFieldByName(record.get(), "Ts", 0, DoubleVar("Ts", {1, 1}, ts, nullptr));
  for (const auto& [name, list] : texts) {
    if (!list->empty()) Mat_VarSetStructFieldByName(record.get(), name, 0, TextCell(name, *list));
  }
  if (Mat_VarWrite(mat.get(), record.get(), MAT_COMPRESSION_NONE) != 0 || !mat.Close()) {
    return InvalidArgument("--out", "cannot write '" + path + "': " + matio::LastMessage());
  }
  return Status::Ok();
}

}  // namespace servotune::formats
