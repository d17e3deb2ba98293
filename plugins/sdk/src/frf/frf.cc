#include "servotune/sdk/frf.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include "servotune/sdk/text.h"

namespace servotune::frf {

Frf::Frf(Eigen::ArrayXd freq, int outputs_, int inputs_)
    : freq_hz(std::move(freq)),
      outputs(outputs_),
      inputs(inputs_),
      values(Eigen::ArrayXXcd::Zero(freq_hz.size(), outputs_ * inputs_)) {}

Eigen::MatrixXcd Frf::at(int k) const {
  Eigen::MatrixXcd m(outputs, inputs);
  for (int o = 0; o < outputs; ++o)
    for (int i = 0; i < inputs; ++i) m(o, i) = values(k, column(o, i));
  return m;
}

void Frf::set(int k, const Eigen::MatrixXcd& m) {
  for (int o = 0; o < outputs; ++o)
    for (int i = 0; i < inputs; ++i) values(k, column(o, i)) = m(o, i);
}

namespace {

// Built by appending: GCC 12 warns falsely (-Wrestrict) on "[" + std::to_string(k).
std::string Index(int k) {
  std::string s(1, '[');
  s += std::to_string(k);
  s += ']';
  return s;
}

// "[k=3][out=0][in=1]": a value's place in the row-major [k][out][in] layout of the proto.
std::string EntryIndex(int k, int o, int i) {
  std::string s = "[k=";
  s += std::to_string(k);
  s += "][out=";
  s += std::to_string(o);
  s += "][in=";
  s += std::to_string(i);
  s += ']';
  return s;
}

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

Status CheckNames(const std::vector<std::string>& names, int count, const char* field,
                  const char* what) {
  if (names.empty() || static_cast<int>(names.size()) == count) return Status::Ok();
  return InvalidArgument(field, std::to_string(names.size()) + " names, expected 0 or " +
                                    std::to_string(count) + " (one per " + what + ")");
}

// The first non-finite value in proto order ([k][out][in], re before im), if any.
Status CheckFinite(const Frf& frf) {
  const auto& v = frf.values;
  if (v.real().isFinite().all() && v.imag().isFinite().all()) return Status::Ok();
  for (int k = 0; k < frf.points(); ++k)
    for (int o = 0; o < frf.outputs; ++o)
      for (int i = 0; i < frf.inputs; ++i) {
        const Complex z = v(k, frf.column(o, i));
        if (!std::isfinite(z.real()))
          return InvalidArgument("re" + EntryIndex(k, o, i), Number(z.real()) + " is not finite");
        if (!std::isfinite(z.imag()))
          return InvalidArgument("im" + EntryIndex(k, o, i), Number(z.imag()) + " is not finite");
      }
  return Status::Ok();
}

Status CheckCoherence(const Frf& frf) {
  const auto& c = frf.coherence;
  if (c.size() == 0) return Status::Ok();
  if (c.rows() != frf.points() || c.cols() != frf.values.cols())
    return InvalidArgument("coherence", Size(c.rows(), c.cols()) + ", expected " +
                                            Size(frf.points(), frf.values.cols()) + " or empty");
  if ((c >= 0.0 && c <= 1.0).all()) return Status::Ok();  // false for NaN
  for (int k = 0; k < frf.points(); ++k)
    for (int o = 0; o < frf.outputs; ++o)
      for (int i = 0; i < frf.inputs; ++i) {
        const double x = c(k, frf.column(o, i));
        if (!(x >= 0.0 && x <= 1.0))
          return InvalidArgument("coherence" + EntryIndex(k, o, i),
                                 Number(x) + " is outside [0, 1]");
      }
  return Status::Ok();
}

// The discrete one of two factors' sample times (a's if both are discrete).
double CombinedSampleTime(const Frf& a, const Frf& b) {
  return a.sample_time_s > 0.0 ? a.sample_time_s : b.sample_time_s;
}

}  // namespace

Status ValidateGrid(const Eigen::ArrayXd& freq_hz, std::string_view field) {
  const std::string name(field);
  if (freq_hz.size() == 0) return InvalidArgument(name, "empty grid (at least one point needed)");
  if (freq_hz.size() > std::numeric_limits<int>::max())
    return InvalidArgument(name, std::to_string(freq_hz.size()) + " points is too many");
  // Fast path: one vectorised pass; locate the first offender only when something is wrong.
  const Eigen::Index n = freq_hz.size();
  const bool all_good = freq_hz.isFinite().all() && (freq_hz > 0.0).all() &&
                        (n < 2 || (freq_hz.tail(n - 1) > freq_hz.head(n - 1)).all());
  if (all_good) return Status::Ok();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double f = freq_hz[k];
    const std::string at = name + Index(static_cast<int>(k));
    if (!std::isfinite(f)) return InvalidArgument(at, Number(f) + " is not finite");
    if (!(f > 0.0)) return InvalidArgument(at, Number(f) + " is not positive");
    if (k > 0 && !(f > freq_hz[k - 1]))
      return InvalidArgument(
          at, Number(f) + " is not greater than the previous " + Number(freq_hz[k - 1]));
  }
  return Status::Ok();
}

Status Validate(const Frf& frf) {
  if (frf.outputs < 1)
    return InvalidArgument("outputs", std::to_string(frf.outputs) + ", expected >= 1");
  if (frf.inputs < 1)
    return InvalidArgument("inputs", std::to_string(frf.inputs) + ", expected >= 1");
  if (Status s = CheckNames(frf.output_names, frf.outputs, "output_names", "output"); !s.ok())
    return s;
  if (Status s = CheckNames(frf.input_names, frf.inputs, "input_names", "input"); !s.ok()) return s;
  if (Status s = CheckNames(frf.output_units, frf.outputs, "output_units", "output"); !s.ok())
    return s;
  if (Status s = CheckNames(frf.input_units, frf.inputs, "input_units", "input"); !s.ok()) return s;
  if (Status s = ValidateGrid(frf.freq_hz); !s.ok()) return s;
  const std::int64_t columns = std::int64_t{frf.outputs} * frf.inputs;
  if (frf.values.rows() != frf.points() || frf.values.cols() != columns)
    return InvalidArgument("values", Size(frf.values.rows(), frf.values.cols()) + ", expected " +
                                         Size(frf.points(), columns) +
                                         " (points x outputs*inputs)");
  if (Status s = CheckFinite(frf); !s.ok()) return s;
  if (Status s = CheckCoherence(frf); !s.ok()) return s;
  if (!std::isfinite(frf.sample_time_s))
    return InvalidArgument("sample_time_s", Number(frf.sample_time_s) + " is not finite");
  if (frf.sample_time_s < 0.0)
    return InvalidArgument(
        "sample_time_s", Number(frf.sample_time_s) + " is negative (0 means continuous-time data)");
  return Status::Ok();
}

Status SameGrid(const Frf& a, const Frf& b, std::string_view a_name, std::string_view b_name) {
  constexpr double kRelativeTolerance = 1e-9;
  const std::string a_field = std::string(a_name) + ".freq_hz";
  const std::string b_field = std::string(b_name) + ".freq_hz";
  if (a.points() != b.points())
    return InvalidArgument(b_field, std::to_string(b.points()) + " points, expected " +
                                        std::to_string(a.points()) + " as in " + a_field +
                                        " (the grids must match)");
  const Eigen::ArrayXd tolerance = kRelativeTolerance * a.freq_hz.abs();
  if (((a.freq_hz - b.freq_hz).abs() <= tolerance).all()) return Status::Ok();
  for (int k = 0; k < a.points(); ++k)
    if (!(std::abs(a.freq_hz[k] - b.freq_hz[k]) <= tolerance[k]))
      return InvalidArgument(b_field + Index(k), Number(b.freq_hz[k]) + " differs from " + a_field +
                                                     Index(k) + " = " + Number(a.freq_hz[k]) +
                                                     " (the grids must match)");
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// Matrix helpers: loops over the (few) matrix entries, each an Eigen expression over all K points.

Frf SubMatrix(const Frf& frf, const std::vector<int>& rows, const std::vector<int>& cols) {
  Frf out(frf.freq_hz, static_cast<int>(rows.size()), static_cast<int>(cols.size()));
  out.sample_time_s = frf.sample_time_s;
  out.name = frf.name;
  const bool has_coherence = frf.coherence.size() > 0;
  if (has_coherence) out.coherence.resize(out.points(), out.values.cols());
  for (int r = 0; r < out.outputs; ++r)
    for (int c = 0; c < out.inputs; ++c) {
      eigen_assert(rows[r] >= 0 && rows[r] < frf.outputs && cols[c] >= 0 && cols[c] < frf.inputs);
      const int from = frf.column(rows[r], cols[c]);
      out.values.col(out.column(r, c)) = frf.values.col(from);
      if (has_coherence) out.coherence.col(out.column(r, c)) = frf.coherence.col(from);
    }
  if (!frf.output_names.empty())
    for (int r : rows) out.output_names.push_back(frf.output_names[r]);
  if (!frf.input_names.empty())
    for (int c : cols) out.input_names.push_back(frf.input_names[c]);
  if (!frf.output_units.empty())
    for (int r : rows) out.output_units.push_back(frf.output_units[r]);
  if (!frf.input_units.empty())
    for (int c : cols) out.input_units.push_back(frf.input_units[c]);
  return out;
}

Frf Entry(const Frf& frf, int o, int i) { return SubMatrix(frf, {o}, {i}); }

StatusOr<Frf> Multiply(const Frf& a, const Frf& b) {
  if (Status s = SameGrid(a, b, "a", "b"); !s.ok()) return s;
  if (a.inputs != b.outputs)
    return InvalidArgument("b.outputs", std::to_string(b.outputs) + ", expected " +
                                            std::to_string(a.inputs) + " = a.inputs (a is " +
                                            Size(a.outputs, a.inputs) + ", b is " +
                                            Size(b.outputs, b.inputs) + ")");
  Frf out(a.freq_hz, a.outputs, b.inputs);
  out.sample_time_s = CombinedSampleTime(a, b);
  out.output_names = a.output_names;
  out.input_names = b.input_names;
  // (a b)_oj = sum_m a_om b_mj, each term a product of two K-vectors.
  for (int o = 0; o < a.outputs; ++o)
    for (int j = 0; j < b.inputs; ++j) {
      auto dst = out.values.col(out.column(o, j));
      dst = a.values.col(a.column(o, 0)) * b.values.col(b.column(0, j));
      for (int m = 1; m < a.inputs; ++m)
        dst += a.values.col(a.column(o, m)) * b.values.col(b.column(m, j));
    }
  return out;
}

StatusOr<Frf> Add(const Frf& a, const Frf& b) {
  if (Status s = SameGrid(a, b, "a", "b"); !s.ok()) return s;
  if (a.outputs != b.outputs || a.inputs != b.inputs)
    return InvalidArgument(
        "b", Size(b.outputs, b.inputs) + ", expected " + Size(a.outputs, a.inputs) + " as a");
  Frf out(a.freq_hz, a.outputs, a.inputs);
  out.values = a.values + b.values;
  out.sample_time_s = CombinedSampleTime(a, b);
  out.output_names = a.output_names;
  out.input_names = a.input_names;
  return out;
}

Frf Identity(const Eigen::ArrayXd& freq_hz, int n) {
  Frf out(freq_hz, n, n);
  for (int d = 0; d < n; ++d) out.values.col(out.column(d, d)).setOnes();
  return out;
}

StatusOr<Frf> Diagonal(const Eigen::ArrayXd& freq_hz, const std::vector<Eigen::ArrayXcd>& entries) {
  if (entries.empty()) return InvalidArgument("entries", "no entries (at least one needed)");
  const int n = static_cast<int>(entries.size());
  for (int d = 0; d < n; ++d)
    if (entries[d].size() != freq_hz.size())
      return InvalidArgument("entries" + Index(d), std::to_string(entries[d].size()) +
                                                       " points, expected " +
                                                       std::to_string(freq_hz.size()));
  Frf out(freq_hz, n, n);
  for (int d = 0; d < n; ++d) out.values.col(out.column(d, d)) = entries[d];
  return out;
}

StatusOr<Frf> Diagonal(const std::vector<Frf>& siso) {
  if (siso.empty()) return InvalidArgument("", "no entries (at least one needed)");
  std::vector<Eigen::ArrayXcd> entries;
  entries.reserve(siso.size());
  double sample_time_s = 0.0;
  for (int d = 0; d < static_cast<int>(siso.size()); ++d) {
    if (siso[d].outputs != 1 || siso[d].inputs != 1)
      return InvalidArgument(Index(d), Size(siso[d].outputs, siso[d].inputs) + ", expected 1 x 1");
    if (Status s = SameGrid(siso[0], siso[d], "[0]", Index(d)); !s.ok()) return s;
    if (sample_time_s == 0.0) sample_time_s = siso[d].sample_time_s;
    entries.push_back(siso[d].values.col(0));
  }
  StatusOr<Frf> out = Diagonal(siso[0].freq_hz, entries);
  if (out.ok()) out->sample_time_s = sample_time_s;
  return out;
}

StatusOr<Frf> Inverse(const Frf& a) {
  if (a.outputs != a.inputs)
    return InvalidArgument("outputs", Size(a.outputs, a.inputs) + " is not square");
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const int n = a.outputs;
  Frf out(a.freq_hz, n, n);
  out.sample_time_s = a.sample_time_s;
  out.output_names = a.input_names;
  out.input_names = a.output_names;
  auto singular_at = [&](int k) {
    return InvalidArgument("values[k=" + std::to_string(k) + "]",
                           "the " + Size(n, n) + " matrix at " + Number(a.freq_hz[k]) +
                               " Hz is singular to working precision");
  };
  if (n == 1) {
    const auto x = a.values.col(0);
    for (int k = 0; k < a.points(); ++k)
      if (x[k] == Complex(0.0)) return singular_at(k);
    out.values.col(0) = x.inverse();
    return out;
  }
  if (n == 2) {
    // [p q; r s]^-1 = [s -q; -r p] / (p s - q r).
    const auto p = a.values.col(0), q = a.values.col(1), r = a.values.col(2), s = a.values.col(3);
    const Eigen::ArrayXcd det = p * s - q * r;
    const Eigen::ArrayXd scale = p.abs() * s.abs() + q.abs() * r.abs();
    for (int k = 0; k < a.points(); ++k)
      if (!(std::abs(det[k]) > 8.0 * kEps * scale[k])) return singular_at(k);
    out.values.col(0) = s / det;
    out.values.col(1) = -q / det;
    out.values.col(2) = -r / det;
    out.values.col(3) = p / det;
    return out;
  }
  // General n: one LU per point, with the work matrices allocated once.
  Eigen::MatrixXcd m(n, n), inverse(n, n);
  const Eigen::MatrixXcd identity = Eigen::MatrixXcd::Identity(n, n);
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(n);
  for (int k = 0; k < a.points(); ++k) {
    for (int o = 0; o < n; ++o)
      for (int i = 0; i < n; ++i) m(o, i) = a.values(k, a.column(o, i));
    lu.compute(m);
    if (!(lu.rcond() > 8.0 * kEps * n)) return singular_at(k);
    inverse.noalias() = lu.solve(identity);
    for (int o = 0; o < n; ++o)
      for (int i = 0; i < n; ++i) out.values(k, out.column(o, i)) = inverse(o, i);
  }
  return out;
}

}  // namespace servotune::frf
