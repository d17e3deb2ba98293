// Frequency response data (DESIGN.md §2): a strictly increasing grid f_k [Hz] and a complex
// outputs x inputs matrix per grid point. Stored as one K x (outputs*inputs) complex array, column
// o*inputs + i holding entry (o, i) over frequency, so a whole constraint family over the grid is
// one vectorised Eigen expression.
//
// The data may be continuous-time (sample_time_s = 0: H(j 2 pi f)) or the response of a discrete
// system sampled at sample_time_s (H(exp(j 2 pi f T))); the grid is in Hz either way.
//
// Every function below that takes user data checks it and returns a Status naming the field at
// fault, relative to the Frf ("freq_hz[17]", "re[k=3][out=0][in=1]"); callers add their own prefix
// with Status::WithFieldPrefix("plant"). Complex entries are named by the proto fields re / im.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::v1 {
class FrequencyResponse;
}

namespace servotune::frf {

using Complex = std::complex<double>;

struct Frf {
  Eigen::ArrayXd freq_hz;  // K, strictly increasing, > 0 [Hz]
  int outputs = 0;
  int inputs = 0;
  Eigen::ArrayXXcd values;     // K x (outputs*inputs)
  double sample_time_s = 0.0;  // 0 = continuous-time data
  std::vector<std::string> output_names;
  std::vector<std::string> input_names;
  // Empty or one per output / input: the signals' physical units ("m", "N"), as files carry them.
  std::vector<std::string> output_units;
  std::vector<std::string> input_units;
  std::string name;
  // Optional measurement coherence in [0, 1]: empty, or K x (outputs*inputs) like values.
  Eigen::ArrayXXd coherence;

  Frf() = default;
  // A zero FRF of the given size on the grid.
  Frf(Eigen::ArrayXd freq, int outputs, int inputs);

  int points() const { return static_cast<int>(freq_hz.size()); }
  int column(int o, int i) const { return o * inputs + i; }
  // Entry (o, i) over frequency, as a K-vector.
  auto entry(int o, int i) { return values.col(column(o, i)); }
  auto entry(int o, int i) const { return values.col(column(o, i)); }
  // The outputs x inputs matrix at grid point k.
  Eigen::MatrixXcd at(int k) const;
  void set(int k, const Eigen::MatrixXcd& m);
  Eigen::ArrayXd omega_rad_s() const { return 2.0 * EIGEN_PI * freq_hz; }
};

// ---------------------------------------------------------------------------------------------
// Validation

// Checks sizes (values is points x outputs*inputs, outputs and inputs >= 1, names and units empty
// or one per output/input, coherence empty or the size of values and within [0, 1]), the grid
// (non-empty, every f_k finite, > 0 and strictly increasing), every value finite, sample_time_s
// finite >= 0.
Status Validate(const Frf& frf);

// Checks that a and b are on the same grid: same number of points and |f_a - f_b| <= 1e-9 |f_a|
// at every point. a_name / b_name are the field paths used in the message ("plant", "controller");
// the error's field is b_name + ".freq_hz[k]".
Status SameGrid(const Frf& a, const Frf& b, std::string_view a_name = "a",
                std::string_view b_name = "b");

// Checks a frequency grid on its own (non-empty, finite, > 0, strictly increasing); field is
// "<field>[k]".
Status ValidateGrid(const Eigen::ArrayXd& freq_hz, std::string_view field = "freq_hz");

// The index of the grid line nearest to f_hz > 0 in log f (a strictly increasing, positive grid:
// the distance engineers read off a Bode plot), the first or last line for an f outside the grid.
int NearestIndex(const Eigen::ArrayXd& freq_hz, double f_hz);

// ---------------------------------------------------------------------------------------------
// Protobuf conversion (servotune.v1.FrequencyResponse, row-major re/im[(k*outputs + o)*inputs + i])

// Checks the proto's sizes against freq_hz x outputs x inputs (messages name the proto field),
// converts, and runs Validate.
StatusOr<Frf> FromProto(const servotune::v1::FrequencyResponse& proto);
void ToProto(const Frf& frf, servotune::v1::FrequencyResponse* proto);

// ---------------------------------------------------------------------------------------------
// Interpolation

// The response on new_freq_hz, interpolating log-magnitude and unwrapped phase linearly in
// log-frequency between neighbouring grid points (what engineers expect for lightly damped FRFs:
// a power-law segment |H| ~ f^n is reproduced exactly, and a resonance's phase swing is not cut
// short the way interpolating re/im would). Points of new_freq_hz that lie on the data grid get
// the data value exactly. Refuses extrapolation: every new frequency must lie inside
// [freq_hz.front(), freq_hz.back()] (within a relative 1e-9, which is clamped). new_freq_hz must
// itself be a valid grid. Coherence, if present, is interpolated linearly in log-frequency.
StatusOr<Frf> Interpolate(const Frf& frf, const Eigen::ArrayXd& new_freq_hz);

// ---------------------------------------------------------------------------------------------
// Matrix helpers, per grid point and vectorised over frequency. Names, sample time and coherence
// follow the obvious rule (kept where they still mean something, dropped otherwise).

// The rows x cols sub-matrix. Precondition: every index is in range (checked by eigen_assert).
Frf SubMatrix(const Frf& frf, const std::vector<int>& rows, const std::vector<int>& cols);
// Entry (o, i) as a 1x1 Frf.
Frf Entry(const Frf& frf, int o, int i);

// a(f_k) * b(f_k) at every point, e.g. the loop P*C. Same grid and a.inputs == b.outputs required.
// sample_time_s of the product is that of whichever factor is discrete (a's if both are).
StatusOr<Frf> Multiply(const Frf& a, const Frf& b);
// a(f_k) + b(f_k). Same grid and same size required.
StatusOr<Frf> Add(const Frf& a, const Frf& b);
// The n x n identity on a grid.
Frf Identity(const Eigen::ArrayXd& freq_hz, int n);
// diag(entries[0], ..., entries[n-1]) on a grid; every entry must have freq_hz.size() points.
StatusOr<Frf> Diagonal(const Eigen::ArrayXd& freq_hz, const std::vector<Eigen::ArrayXcd>& entries);
// diag of SISO (1x1) FRFs that share one grid, e.g. a decentralised controller diag(C_1, ..., C_n).
StatusOr<Frf> Diagonal(const std::vector<Frf>& siso);
// a(f_k)^-1 at every point (square a). Closed form for n <= 2, LU otherwise. Fails, naming the
// grid point, where the matrix is singular to working precision.
StatusOr<Frf> Inverse(const Frf& a);

}  // namespace servotune::frf
