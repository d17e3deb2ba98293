// libmatio through one RAII owner per handle, and the conversions the .mat reader needs: a
// numeric array (any class, real or complex) as doubles, char arrays and cells of them as text.
#pragma once

#include <matio.h>

#include <string>
#include <utility>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::formats::matio {

// The last message libmatio logged (its errors are otherwise printed on stderr).
std::string LastMessage();
// Routes libmatio's log into LastMessage(); idempotent.
void CaptureLog();

class File {
 public:
  File() = default;
  explicit File(mat_t* mat) : mat_(mat) {}
  File(File&& o) noexcept : mat_(std::exchange(o.mat_, nullptr)) {}
  File& operator=(File&& o) noexcept {
    std::swap(mat_, o.mat_);
    return *this;
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File() {
    if (mat_ != nullptr) Mat_Close(mat_);
  }
  mat_t* get() const { return mat_; }
  explicit operator bool() const { return mat_ != nullptr; }
  // Closes now (flushes a file being written); false if that failed.
  bool Close() {
    const bool ok = mat_ == nullptr || Mat_Close(mat_) == 0;
    mat_ = nullptr;
    return ok;
  }

 private:
  mat_t* mat_ = nullptr;
};

class Var {
 public:
  Var() = default;
  explicit Var(matvar_t* var) : var_(var) {}
  Var(Var&& o) noexcept : var_(std::exchange(o.var_, nullptr)) {}
  Var& operator=(Var&& o) noexcept {
    std::swap(var_, o.var_);
    return *this;
  }
  Var(const Var&) = delete;
  Var& operator=(const Var&) = delete;
  ~Var() {
    if (var_ != nullptr) Mat_VarFree(var_);
  }
  matvar_t* get() const { return var_; }
  matvar_t* release() { return std::exchange(var_, nullptr); }
  explicit operator bool() const { return var_ != nullptr; }

 private:
  matvar_t* var_ = nullptr;
};

// "complex double 2x3x60", "struct 1x1", "char 1x5".
std::string Describe(const matvar_t* var);

// A numeric array in MATLAB's column-major order.
struct Array {
  std::vector<std::size_t> dims;
  std::vector<double> re, im;  // im empty for a real array
  std::size_t size() const { return re.size(); }
};

// The array of a read variable; `name` for messages ("sys.Frequency").
StatusOr<Array> NumericArray(const matvar_t* var, const std::string& name);
// A char array's text (a 1 x n or n x 1 char array).
StatusOr<std::string> Text(const matvar_t* var, const std::string& name);
// A cell array of char arrays, or the rows of a char matrix.
StatusOr<std::vector<std::string>> TextList(const matvar_t* var, const std::string& name);

// MATLAB's 1-based subscript of linear index i of an array of size dims: "(2,3,17)".
std::string Subscript(const std::vector<std::size_t>& dims, std::size_t i);

}  // namespace servotune::formats::matio
