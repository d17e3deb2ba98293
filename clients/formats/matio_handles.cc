#include "matio_handles.h"

#include <cstdint>
#include <cstring>
#include <mutex>

#include "servotune/sdk/text.h"

namespace servotune::formats::matio {
namespace {

thread_local std::string last_message;

void Log(int /*level*/, char* message) { last_message = message ? message : ""; }

const char* ClassName(matio_classes c) {
  switch (c) {
    case MAT_C_EMPTY:
      return "empty";
    case MAT_C_CELL:
      return "cell";
    case MAT_C_STRUCT:
      return "struct";
    case MAT_C_OBJECT:
      return "object";
    case MAT_C_CHAR:
      return "char";
    case MAT_C_SPARSE:
      return "sparse";
    case MAT_C_DOUBLE:
      return "double";
    case MAT_C_SINGLE:
      return "single";
    case MAT_C_INT8:
      return "int8";
    case MAT_C_UINT8:
      return "uint8";
    case MAT_C_INT16:
      return "int16";
    case MAT_C_UINT16:
      return "uint16";
    case MAT_C_INT32:
      return "int32";
    case MAT_C_UINT32:
      return "uint32";
    case MAT_C_INT64:
      return "int64";
    case MAT_C_UINT64:
      return "uint64";
    case MAT_C_FUNCTION:
      return "function";
    case MAT_C_OPAQUE:
      return "opaque";
  }
  return "unknown";
}

std::size_t Elements(const matvar_t* var) {
  std::size_t n = 1;
  for (int d = 0; d < var->rank; ++d) n *= var->dims[d];
  return n;
}

// Element i of a numeric buffer of data type t, as a double.
bool ReadElement(const void* data, matio_types t, std::size_t i, double* out) {
  switch (t) {
    case MAT_T_DOUBLE:
      *out = static_cast<const double*>(data)[i];
      return true;
    case MAT_T_SINGLE:
      *out = static_cast<const float*>(data)[i];
      return true;
    case MAT_T_INT8:
      *out = static_cast<const std::int8_t*>(data)[i];
      return true;
    case MAT_T_UINT8:
      *out = static_cast<const std::uint8_t*>(data)[i];
      return true;
    case MAT_T_INT16:
      *out = static_cast<const std::int16_t*>(data)[i];
      return true;
    case MAT_T_UINT16:
      *out = static_cast<const std::uint16_t*>(data)[i];
      return true;
    case MAT_T_INT32:
      *out = static_cast<const std::int32_t*>(data)[i];
      return true;
    case MAT_T_UINT32:
      *out = static_cast<const std::uint32_t*>(data)[i];
      return true;
    case MAT_T_INT64:
      *out = static_cast<double>(static_cast<const std::int64_t*>(data)[i]);
      return true;
    case MAT_T_UINT64:
      *out = static_cast<double>(static_cast<const std::uint64_t*>(data)[i]);
      return true;
    default:
      return false;
  }
}

}  // namespace

std::string LastMessage() { return last_message; }

void CaptureLog() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("servotune", Log); });
}

std::string Describe(const matvar_t* var) {
  std::string d = var->isComplex ? "complex " : "";
  d += ClassName(var->class_type);
  d += " ";
  for (int i = 0; i < var->rank; ++i) {
    if (i) d += 'x';
    d += std::to_string(var->dims[i]);
  }
  return d;
}

std::string Subscript(const std::vector<std::size_t>& dims, std::size_t i) {
  std::string s = "(";
  for (std::size_t d = 0; d < dims.size(); ++d) {
    if (d) s += ',';
    s += std::to_string(i % dims[d] + 1);
    i /= dims[d];
  }
  return s + ")";
}

StatusOr<Array> NumericArray(const matvar_t* var, const std::string& name) {
  const bool numeric = var->class_type >= MAT_C_DOUBLE && var->class_type <= MAT_C_UINT64;
  if (!numeric || var->isLogical) {
    return InvalidArgument(name, "is " + Describe(var) + ", not a numeric array");
  }
  Array a;
  a.dims.assign(var->dims, var->dims + var->rank);
  const std::size_t n = Elements(var);
  a.re.resize(n);
  if (var->isComplex) a.im.resize(n);
  if (n == 0) return a;
  if (var->data == nullptr) return InvalidArgument(name, "has no data");
  const void* re = var->data;
  const void* im = nullptr;
  if (var->isComplex) {
    const auto* split = static_cast<const mat_complex_split_t*>(var->data);
    re = split->Re;
    im = split->Im;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!ReadElement(re, var->data_type, i, &a.re[i]) ||
        (im != nullptr && !ReadElement(im, var->data_type, i, &a.im[i]))) {
      return InvalidArgument(
          name, Format("data type %d of %s is not read", var->data_type, Describe(var).c_str()));
    }
  }
  return a;
}

StatusOr<std::string> Text(const matvar_t* var, const std::string& name) {
  if (var->class_type != MAT_C_CHAR) {
    return InvalidArgument(name, "is " + Describe(var) + ", not text (a char array)");
  }
  const std::size_t n = Elements(var);
  std::string text;
  text.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    unsigned code = 0;
    switch (var->data_size) {
      case 1:
        code = static_cast<const std::uint8_t*>(var->data)[i];
        break;
      case 2:
        code = static_cast<const std::uint16_t*>(var->data)[i];
        break;
      case 4:
        code = static_cast<const std::uint32_t*>(var->data)[i];
        break;
      default:
        return InvalidArgument(name, "has characters of an unknown size");
    }
    text += code < 128 ? static_cast<char>(code) : '?';
  }
  return text;
}

StatusOr<std::vector<std::string>> TextList(const matvar_t* var, const std::string& name) {
  std::vector<std::string> list;
  if (var->class_type == MAT_C_CHAR) {
    // A char matrix: one name per row (column-major storage).
    StatusOr<std::string> all = Text(var, name);
    if (!all.ok()) return all.status();
    const std::size_t rows = var->rank >= 1 ? var->dims[0] : 0;
    const std::size_t cols = rows ? all->size() / rows : 0;
    for (std::size_t r = 0; r < rows; ++r) {
      std::string row;
      for (std::size_t c = 0; c < cols; ++c) row += (*all)[c * rows + r];
      while (!row.empty() && row.back() == ' ') row.pop_back();
      list.push_back(row);
    }
    return list;
  }
  if (var->class_type != MAT_C_CELL) {
    return InvalidArgument(name, "is " + Describe(var) + ", not a cell array of text");
  }
  const std::size_t n = Elements(var);
  for (std::size_t i = 0; i < n; ++i) {
    const matvar_t* cell = Mat_VarGetCell(const_cast<matvar_t*>(var), static_cast<int>(i));
    if (cell == nullptr)
      return InvalidArgument(name + "{" + std::to_string(i + 1) + "}", "is empty");
    if (cell->class_type == MAT_C_EMPTY || Elements(cell) == 0) {
      list.emplace_back();
      continue;
    }
    StatusOr<std::string> text = Text(cell, name + "{" + std::to_string(i + 1) + "}");
    if (!text.ok()) return text.status();
    list.push_back(*text);
  }
  return list;
}

}  // namespace servotune::formats::matio
