// .mat FRF reader (mat_frf.h): find the layout, read the arrays, check them element by element,
// naming the variable and MATLAB subscript of anything wrong.
#include <cctype>
#include <cmath>
#include <numbers>

#include "matio_handles.h"
#include "servotune/formats/mat_frf.h"
#include "servotune/sdk/text.h"

namespace servotune::formats {
namespace {

using matio::Var;

constexpr const char* kResponse = "ResponseData";
constexpr const char* kFrequency = "Frequency";

// Where the data is: a struct's fields or top-level variables, and the two arrays' names.
struct Layout {
  std::string struct_name;  // empty: top-level variables
  std::string response = kResponse, frequency = kFrequency;
  bool frd = true;  // the frd's other fields (FrequencyUnit, Ts, names, units) are read
  std::string Path(const std::string& part) const {
    return struct_name.empty() ? part : struct_name + "." + part;
  }
};

struct VariableInfo {
  std::string name, description;
  bool frd_struct = false;  // a struct with ResponseData and Frequency fields
};

std::vector<VariableInfo> ListVariables(mat_t* mat) {
  std::vector<VariableInfo> list;
  Mat_Rewind(mat);
  while (Var info{Mat_VarReadNextInfo(mat)}) {
    VariableInfo v;
    v.name = info.get()->name ? info.get()->name : "";
    v.description = matio::Describe(info.get());
    if (info.get()->class_type == MAT_C_STRUCT) {
      v.frd_struct = Mat_VarGetStructFieldByName(info.get(), kResponse, 0) != nullptr &&
                     Mat_VarGetStructFieldByName(info.get(), kFrequency, 0) != nullptr;
    }
    list.push_back(std::move(v));
  }
  return list;
}

std::string VariableList(const std::vector<VariableInfo>& variables) {
  std::string text;
  for (const VariableInfo& v : variables) {
    if (!text.empty()) text += ", ";
    text += v.name + " (" + v.description + ")";
  }
  return text.empty() ? "none" : text;
}

StatusOr<Layout> FindLayout(const std::vector<VariableInfo>& variables, const std::string& path,
                            const std::string& requested) {
  const auto find = [&](const std::string& name) -> const VariableInfo* {
    for (const VariableInfo& v : variables) {
      if (v.name == name) return &v;
    }
    return nullptr;
  };
  Layout layout;
  if (const std::size_t comma = requested.find(','); comma != std::string::npos) {
    layout.response = requested.substr(0, comma);
    layout.frequency = requested.substr(comma + 1);
    layout.frd = false;
    for (const std::string& name : {layout.response, layout.frequency}) {
      if (find(name) == nullptr) {
        return InvalidArgument("--var", "no variable '" + name + "' in " + path + "; it has " +
                                            VariableList(variables));
      }
    }
    return layout;
  }
  if (!requested.empty()) {
    const VariableInfo* v = find(requested);
    if (v == nullptr) {
      return InvalidArgument("--var", "no variable '" + requested + "' in " + path + "; it has " +
                                          VariableList(variables));
    }
    if (!v->frd_struct) {
      return InvalidArgument("--var", requested + " is " + v->description +
                                          ", not a struct with ResponseData and Frequency; for "
                                          "plain arrays name both: --var RESPONSE,FREQUENCY");
    }
    layout.struct_name = requested;
    return layout;
  }
  if (find(kResponse) != nullptr && find(kFrequency) != nullptr) return layout;
  const VariableInfo* only = nullptr;
  int structs = 0;
  for (const VariableInfo& v : variables) {
    if (!v.frd_struct) continue;
    ++structs;
    only = &v;
  }
  if (structs == 1) {
    layout.struct_name = only->name;
    return layout;
  }
  return InvalidArgument("--var",
                         Format("%s: %s; name the struct (--var NAME) or the arrays (--var "
                                "RESPONSE,FREQUENCY). Variables: %s",
                                path.c_str(),
                                structs == 0 ? "no frd layout (ResponseData and Frequency) found"
                                             : "several structs hold an frd layout",
                                VariableList(variables).c_str()));
}

// The variables (or the struct) of a layout, read, with their owners.
class Parts {
 public:
  Status Read(mat_t* mat, const Layout& layout) {
    layout_ = layout;
    if (!layout.struct_name.empty()) {
      top_ = Var(Mat_VarRead(mat, layout.struct_name.c_str()));
      if (!top_) return ReadError(layout.struct_name);
      return Status::Ok();
    }
    for (const std::string& name : {layout.response, layout.frequency}) {
      Var v(Mat_VarRead(mat, name.c_str()));
      if (!v) return ReadError(name);
      owned_.emplace_back(name, std::move(v));
    }
    if (layout.frd) {
      for (const char* name :
           {"FrequencyUnit", "Ts", "OutputName", "InputName", "OutputUnit", "InputUnit"}) {
        Var v(Mat_VarRead(mat, name));
        if (v) owned_.emplace_back(name, std::move(v));
      }
    }
    return Status::Ok();
  }
  // The named part, or null.
  const matvar_t* Get(const std::string& name) const {
    if (top_) return Mat_VarGetStructFieldByName(top_.get(), name.c_str(), 0);
    for (const auto& [n, v] : owned_) {
      if (n == name) return v.get();
    }
    return nullptr;
  }

 private:
  static Status ReadError(const std::string& name) {
    return InvalidArgument(name, "cannot be read: " + matio::LastMessage());
  }
  Layout layout_;
  Var top_;
  std::vector<std::pair<std::string, Var>> owned_;
};

// A frequency unit as Hz = value * multiply / divide (rad/s: / 2 pi, the way the value was made).
struct FrequencyScale {
  double multiply = 1.0, divide = 1.0;
  double Hz(double value) const { return value * multiply / divide; }
};

StatusOr<FrequencyScale> ScaleOf(const std::string& unit, const std::string& field) {
  std::string u;
  for (char c : unit) u += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (u == "hz" || u == "cycles/timeunit" || u == "cycles/s") return FrequencyScale{};
  if (u == "khz") return FrequencyScale{1e3, 1.0};
  if (u == "mhz") return FrequencyScale{1e6, 1.0};
  if (u == "rpm") return FrequencyScale{1.0, 60.0};
  if (u == "rad/s" || u == "rad/sec" || u == "rad/timeunit")
    return FrequencyScale{1.0, 2.0 * std::numbers::pi};
  return InvalidArgument(field, "'" + unit + "' is not a frequency unit (Hz, kHz, rad/s, rpm)");
}

// (outputs, inputs, points) of the response array.
StatusOr<std::array<std::size_t, 3>> ResponseShape(const matio::Array& r, std::size_t points,
                                                   const std::string& name) {
  const auto& d = r.dims;
  if (d.size() == 3) return std::array<std::size_t, 3>{d[0], d[1], d[2]};
  if (d.size() == 2 && (d[0] == 1 || d[1] == 1) && r.size() == points)
    return std::array<std::size_t, 3>{1, 1, points};
  if (d.size() == 2 && points == 1) return std::array<std::size_t, 3>{d[0], d[1], 1};
  return InvalidArgument(name, Format("is %zu-dimensional (%s); an FRF is outputs x inputs x "
                                      "points, or a vector for a SISO response",
                                      d.size(), matio::Subscript(d, r.size() - 1).c_str()));
}

Status ReadNames(const Parts& parts, const Layout& layout, const char* field, std::size_t count,
                 std::vector<std::string>* out) {
  const matvar_t* v = parts.Get(field);
  if (v == nullptr) return Status::Ok();
  StatusOr<std::vector<std::string>> list = matio::TextList(v, layout.Path(field));
  if (!list.ok()) return list.status();
  bool any = false;
  for (const std::string& s : *list) any = any || !s.empty();
  if (!any) return Status::Ok();  // MATLAB's default: a cell of empty names
  if (list->size() != count) {
    return InvalidArgument(layout.Path(field),
                           Format("has %zu entries for %zu channels", list->size(), count));
  }
  *out = std::move(*list);
  return Status::Ok();
}

StatusOr<frf::Frf> BuildFrf(const Parts& parts, const Layout& layout,
                            const MatReadOptions& options) {
  const std::string response_name = layout.Path(layout.response);
  const std::string frequency_name = layout.Path(layout.frequency);
  StatusOr<matio::Array> response = matio::NumericArray(parts.Get(layout.response), response_name);
  if (!response.ok()) return response.status();
  StatusOr<matio::Array> frequency =
      matio::NumericArray(parts.Get(layout.frequency), frequency_name);
  if (!frequency.ok()) return frequency.status();
  const auto& fd = frequency->dims;
  if (fd.size() != 2 || (fd[0] != 1 && fd[1] != 1) || !frequency->im.empty()) {
    return InvalidArgument(frequency_name, "must be a real vector");
  }
  const std::size_t points = frequency->size();
  StatusOr<std::array<std::size_t, 3>> shape = ResponseShape(*response, points, response_name);
  if (!shape.ok()) return shape.status();
  const auto [ny, nu, nf] = *shape;
  if (nf != points) {
    return InvalidArgument(response_name, Format("has %zu points (its last dimension); %s has %zu",
                                                 nf, frequency_name.c_str(), points));
  }
  if (ny == 0 || nu == 0 || nf == 0) return InvalidArgument(response_name, "is empty");

  std::string unit = layout.frd ? "rad/s" : "Hz";
  if (const matvar_t* u = layout.frd ? parts.Get("FrequencyUnit") : nullptr) {
    StatusOr<std::string> text = matio::Text(u, layout.Path("FrequencyUnit"));
    if (!text.ok()) return text.status();
    unit = *text;
  }
  if (!options.frequency_unit.empty()) unit = options.frequency_unit;
  StatusOr<FrequencyScale> scale =
      ScaleOf(unit, options.frequency_unit.empty() ? layout.Path("FrequencyUnit") : "--freq-unit");
  if (!scale.ok()) return scale.status();

  Eigen::ArrayXd freq(static_cast<Eigen::Index>(points));
  for (std::size_t k = 0; k < points; ++k) {
    const double f = scale->Hz(frequency->re[k]);
    const std::string at = frequency_name + "(" + std::to_string(k + 1) + ")";
    if (!std::isfinite(f) || f <= 0) {
      return InvalidArgument(at, Format("%g is not a finite positive frequency", frequency->re[k]));
    }
    if (k > 0 && !(f > freq[k - 1])) {
      return InvalidArgument(at, Format("%.17g is not greater than the previous %.17g",
                                        frequency->re[k], frequency->re[k - 1]));
    }
    freq[static_cast<Eigen::Index>(k)] = f;
  }
  frf::Frf frf(freq, static_cast<int>(ny), static_cast<int>(nu));
  for (std::size_t k = 0; k < nf; ++k) {
    for (std::size_t i = 0; i < nu; ++i) {
      for (std::size_t o = 0; o < ny; ++o) {
        const std::size_t at = o + ny * (i + nu * k);
        const frf::Complex v(response->re[at], response->im.empty() ? 0.0 : response->im[at]);
        if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) {
          return InvalidArgument(response_name + matio::Subscript({ny, nu, nf}, at),
                                 Format("%g%+gi is not finite", v.real(), v.imag()));
        }
        frf.values(static_cast<Eigen::Index>(k),
                   frf.column(static_cast<int>(o), static_cast<int>(i))) = v;
      }
    }
  }
  if (!layout.frd) return frf;
  if (const matvar_t* ts = parts.Get("Ts")) {
    StatusOr<matio::Array> a = matio::NumericArray(ts, layout.Path("Ts"));
    if (!a.ok()) return a.status();
    if (a->size() != 1 || !std::isfinite(a->re[0]) || a->re[0] < 0) {
      return InvalidArgument(layout.Path("Ts"),
                             "must be one finite value >= 0 (0: continuous time; -1, an "
                             "unspecified sample time, is not enough to use the data)");
    }
    frf.sample_time_s = a->re[0];
  }
  if (Status s = ReadNames(parts, layout, "OutputName", ny, &frf.output_names); !s.ok()) return s;
  if (Status s = ReadNames(parts, layout, "InputName", nu, &frf.input_names); !s.ok()) return s;
  if (Status s = ReadNames(parts, layout, "OutputUnit", ny, &frf.output_units); !s.ok()) return s;
  if (Status s = ReadNames(parts, layout, "InputUnit", nu, &frf.input_units); !s.ok()) return s;
  return frf;
}

}  // namespace

StatusOr<frf::Frf> ReadMatFrf(const std::string& path, const MatReadOptions& options) {
  matio::CaptureLog();
  matio::File mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) {
    return InvalidArgument("", "'" + path +
                                   "' is not a MATLAB .mat file (v4, v5 or v7.3) or "
                                   "cannot be opened: " +
                                   matio::LastMessage());
  }
  const std::vector<VariableInfo> variables = ListVariables(mat.get());
  StatusOr<Layout> layout = FindLayout(variables, path, options.variable);
  if (!layout.ok()) return layout.status();
  Parts parts;
  if (Status s = parts.Read(mat.get(), *layout); !s.ok()) return s;
  StatusOr<frf::Frf> frf = BuildFrf(parts, *layout, options);
  if (!frf.ok()) return frf.status();
  if (Status s = frf::Validate(*frf); !s.ok()) return s;
  return frf;
}

}  // namespace servotune::formats
