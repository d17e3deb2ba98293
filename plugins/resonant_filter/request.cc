// Reading and validating a ResonantFilterRequest (request.h).
#include "request.h"

#include <cmath>
#include <limits>
#include <string>

#include "defaults.h"
#include "servotune/sdk/decibel.h"
#include "servotune/sdk/solver_summary_proto.h"
#include "servotune/sdk/text.h"

namespace servotune::resonant_filter {
namespace {

using Eigen::ArrayXd;
using Eigen::ArrayXXcd;
using Eigen::Index;

// One 1 x 1 FRF of a case into column `column` of `out`; its grid must be empty or the request's.
Status ReadSiso(const v1::FrequencyResponse& proto, const ArrayXd& grid, const std::string& field,
                ArrayXXcd* out, int column, double* sample_time_s) {
  const int K = static_cast<int>(grid.size());
  if (proto.outputs() != 1 || proto.inputs() != 1) {
    return InvalidArgument(field, "is " + std::to_string(proto.outputs()) + " x " +
                                      std::to_string(proto.inputs()) + ", expected 1 x 1");
  }
  if (proto.freq_hz_size() != 0) {
    if (proto.freq_hz_size() != K) {
      return InvalidArgument(field + ".freq_hz", "has " + std::to_string(proto.freq_hz_size()) +
                                                     " points, the request's grid " +
                                                     std::to_string(K));
    }
    for (int k = 0; k < K; ++k) {
      if (!(std::abs(proto.freq_hz(k) - grid[k]) <= 1e-9 * std::abs(grid[k]))) {
        return InvalidArgument(Indexed(field + ".freq_hz", k), Format("%.17g", proto.freq_hz(k)) +
                                                                   " differs from the request's " +
                                                                   Format("%.17g", grid[k]));
      }
    }
  }
  if (proto.re_size() != K || proto.im_size() != K) {
    return InvalidArgument(
        field + (proto.re_size() != K ? ".re" : ".im"),
        "has " + std::to_string(proto.re_size() != K ? proto.re_size() : proto.im_size()) +
            " values, expected " + std::to_string(K));
  }
  const Eigen::Map<const ArrayXd> re(proto.re().data(), K), im(proto.im().data(), K);
  for (int k = 0; k < K; ++k) {
    if (!std::isfinite(re[k])) {
      return InvalidArgument(Indexed(field + ".re", k), Format("%g", re[k]) + " is not finite");
    }
    if (!std::isfinite(im[k])) {
      return InvalidArgument(Indexed(field + ".im", k), Format("%g", im[k]) + " is not finite");
    }
  }
  out->col(column).real() = re;
  out->col(column).imag() = im;
  const double ts = proto.sample_time_s();
  if (!(std::isfinite(ts) && ts >= 0)) {
    return InvalidArgument(field + ".sample_time_s", Format("%g", ts) + " is not a sample time");
  }
  if (ts > 0) {
    if (*sample_time_s > 0 && std::abs(ts - *sample_time_s) > 1e-9 * ts) {
      return InvalidArgument(field + ".sample_time_s", Format("%.10g", ts) + " differs from " +
                                                           Format("%.10g", *sample_time_s));
    }
    *sample_time_s = ts;
  }
  return {};
}

// The grid and the plant cases; *frf_sample_time the FRFs' sample time (0: none carries one).
Status ReadCases(const v1::ResonantFilterRequest& request, LoopData* data,
                 double* frf_sample_time) {
  const int K = request.freq_hz_size();
  if (K < 3) return InvalidArgument("freq_hz", "has " + std::to_string(K) + " points, at least 3");
  data->freq_hz = Eigen::Map<const ArrayXd>(request.freq_hz().data(), K);
  for (int k = 0; k < K; ++k) {
    const double f = data->freq_hz[k];
    if (!(std::isfinite(f) && f > 0)) {
      return InvalidArgument(Indexed("freq_hz", k),
                             Format("%g", f) + " is not a positive frequency");
    }
    if (k > 0 && !(f > data->freq_hz[k - 1])) {
      return InvalidArgument(Indexed("freq_hz", k), Format("%.17g", f) +
                                                        " is not greater than the previous " +
                                                        Format("%.17g", data->freq_hz[k - 1]));
    }
  }
  const int C = request.cases_size();
  if (C < 1) return InvalidArgument("cases", "no plant case given");
  // The screened grid indexes 4 constraint families x cases x frequencies with an int.
  if (4.0 * C * K > static_cast<double>(std::numeric_limits<int>::max())) {
    return InvalidArgument("cases", std::to_string(C) + " cases x " + std::to_string(K) +
                                        " points are too many grid points");
  }
  data->gp.resize(K, C);
  data->gv.resize(K, C);
  data->d.resize(K, C);
  *frf_sample_time = 0;
  for (int c = 0; c < C; ++c) {
    const v1::ResonantFilterCase& rc = request.cases(c);
    const std::string field = Indexed("cases", c);
    if (Status s =
            ReadSiso(rc.g_pzt(), data->freq_hz, field + ".g_pzt", &data->gp, c, frf_sample_time);
        !s.ok())
      return s;
    if (Status s =
            ReadSiso(rc.g_vcm(), data->freq_hz, field + ".g_vcm", &data->gv, c, frf_sample_time);
        !s.ok())
      return s;
    if (Status s = ReadSiso(rc.disturbance(), data->freq_hz, field + ".disturbance", &data->d, c,
                            frf_sample_time);
        !s.ok())
      return s;
    data->names.push_back(rc.name().empty() ? "case " + std::to_string(c + 1) : rc.name());
  }
  if (!(data->d.abs().maxCoeff() > 0)) {
    return InvalidArgument("cases", "every disturbance spectrum is zero: nothing to reject");
  }
  // Every case's loop must keep a distance from -1 (else S is undefined there).
  for (int c = 0; c < C; ++c) {
    Index k;
    const double m = (1.0 + data->gp.col(c) + data->gv.col(c)).abs().minCoeff(&k);
    if (!(m > 1e-12)) {
      return InvalidArgument(Indexed("cases", c),
                             "1 + G_p + G_v vanishes at " + Format("%g Hz", data->freq_hz[k]));
    }
  }
  return {};
}

// The sample time and the filter frequencies: given, or how many to pick and how far apart.
Status ReadFilterSettings(const v1::ResonantFilterRequest& request, const LoopData& data,
                          double frf_sample_time, Settings* settings) {
  const int K = data.points();
  const RequestDefaults& d = kDefaults;
  Settings& s = *settings;
  s.sample_time_s = request.sample_time_s();
  if (!(std::isfinite(s.sample_time_s) && s.sample_time_s >= 0)) {
    return InvalidArgument("sample_time_s",
                           Format("%g", s.sample_time_s) + " is not a sample time");
  }
  if (s.sample_time_s == 0) s.sample_time_s = frf_sample_time;
  if (s.sample_time_s == 0) {
    return InvalidArgument("sample_time_s",
                           "0 and the FRFs carry none: the filters need the controller's sample "
                           "time (the FRFs are those of the discrete loop)");
  }
  const double nyquist = 0.5 / s.sample_time_s;
  if (data.freq_hz[K - 1] > nyquist * (1 + 1e-9)) {
    return InvalidArgument(Indexed("freq_hz", K - 1), Format("%.10g Hz", data.freq_hz[K - 1]) +
                                                          " is above the Nyquist " +
                                                          Format("frequency %.10g Hz", nyquist));
  }
  auto n_filters = CheckedOrDefault(request.n_filters(), d.n_filters, "is negative",
                                    [](int v) { return v > 0; });
  if (!n_filters.ok()) return n_filters.status();
  s.n_filters = *n_filters;
  auto spacing =
      CheckedOrDefault(request.min_spacing_hz(), d.min_spacing_hz,
                       "is not a non-negative frequency", [](double v) { return v > 0; });
  if (!spacing.ok()) return spacing.status();
  s.min_spacing_hz = *spacing;
  for (int i = 0; i < request.frequencies_hz_size(); ++i) {
    const double f = request.frequencies_hz(i);
    if (!(std::isfinite(f) && f > 0 && f < nyquist)) {
      return InvalidArgument(
          Indexed("frequencies_hz", i),
          Format("%g Hz", f) + " is not in (0, Nyquist " + Format("%g Hz)", nyquist));
    }
    for (int j = 0; j < i; ++j) {
      if (request.frequencies_hz(j) == f) {
        return InvalidArgument(
            Indexed("frequencies_hz", i),
            Format("%g Hz", f) + " is given twice (also at " + Indexed("frequencies_hz", j) + ")");
      }
    }
    s.frequencies_hz.push_back(f);
  }
  auto zeta = CheckedOrDefault(request.zeta_r(), d.zeta_r, "is not a positive damping",
                               [](double v) { return v > 0; });
  if (!zeta.ok()) return zeta.status();
  s.zeta_r = *zeta;
  return {};
}

// The actuators, the constraints and the CCP's settings.
Status ReadDesignSettings(const v1::ResonantFilterRequest& request, Settings* settings) {
  const RequestDefaults& d = kDefaults;
  Settings& s = *settings;
  switch (request.actuators()) {
    case v1::RESONANT_ACTUATORS_BOTH:
      break;
    case v1::RESONANT_ACTUATORS_PZT:
      s.vcm = false;
      break;
    case v1::RESONANT_ACTUATORS_VCM:
      s.pzt = false;
      break;
    default:
      return InvalidArgument("actuators",
                             std::to_string(request.actuators()) + " is not one of BOTH, PZT, VCM");
  }
  auto positive = [](double v) { return v > 0; };
  auto margin_db = CheckedOrDefault(request.modulus_margin_db(), d.modulus_margin_db,
                                    "is not a non-negative margin in dB", positive);
  if (!margin_db.ok()) return margin_db.status();
  s.margin = FromDb(-*margin_db);
  s.stroke_limit = OrDefault(request.has_stroke_limit(), request.stroke_limit(), d.stroke_limit);
  s.phase_condition =
      OrDefault(request.has_phase_condition(), request.phase_condition(), d.phase_condition);
  auto tolerance = CheckedOrDefault(request.tolerance(), d.tolerance, "is not in [0, 1)",
                                    [](double v) { return v > 0 && v < 1; });
  if (!tolerance.ok()) return tolerance.status();
  s.tolerance = *tolerance;
  auto iterations = CheckedOrDefault(request.max_iterations(), d.max_iterations, "is negative",
                                     [](int v) { return v > 0; });
  if (!iterations.ok()) return iterations.status();
  s.max_iterations = *iterations;
  auto trust = CheckedOrDefault(request.trust_region(), d.trust_region,
                                "is not a non-negative radius", positive);
  if (!trust.ok()) return trust.status();
  s.trust_region = *trust;
  auto backend = conic::BackendFromProto(OrDefault(request.backend(), d.backend), "backend");
  if (!backend.ok()) return backend.status();
  s.backend = *backend;
  s.full_grid = request.full_grid();
  s.omit_spectra = request.omit_spectra();
  if (!(std::isfinite(request.spectrum_bin_hz()) && request.spectrum_bin_hz() >= 0)) {
    return InvalidArgument("spectrum_bin_hz", Format("%g", request.spectrum_bin_hz()) +
                                                  " is not a non-negative bin width in Hz");
  }
  s.spectrum_bin_hz = request.spectrum_bin_hz();
  return {};
}

}  // namespace

Status ReadRequest(const v1::ResonantFilterRequest& request, LoopData* data, Settings* settings) {
  double frf_sample_time = 0;
  if (Status s = ReadCases(request, data, &frf_sample_time); !s.ok()) return s;
  if (Status s = ReadFilterSettings(request, *data, frf_sample_time, settings); !s.ok()) return s;
  return ReadDesignSettings(request, settings);
}

}  // namespace servotune::resonant_filter
