#include "request.h"

#include <cmath>

#include "defaults.h"
#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {
namespace {

// A frequency field that must be finite and > 0 (or 0 for "default", when allowed).
Status CheckFrequency(const std::string& field, double v, bool zero_allowed) {
  if (!std::isfinite(v) || v < 0.0 || (!zero_allowed && v == 0.0))
    return InvalidArgument(field, Format("%g is not a frequency > 0 [Hz]", v));
  return {};
}

Status CheckBelowNyquist(const std::string& field, double f_hz, double sample_time_s) {
  if (sample_time_s > 0.0 && !(f_hz < 0.5 / sample_time_s))
    return InvalidArgument(field, Format("%g Hz is not below the Nyquist frequency %g Hz of "
                                         "sample_time_s %g",
                                         f_hz, 0.5 / sample_time_s, sample_time_s));
  return {};
}

std::vector<std::string> Names(const google::protobuf::RepeatedPtrField<std::string>& given, int n,
                               const char* prefix) {
  std::vector<std::string> names(given.begin(), given.end());
  if (names.empty())
    for (int i = 0; i < n; ++i) names.push_back(prefix + std::to_string(i));
  return names;
}

Status ReadBands(const v1::LoopShapingRequest& r, DesignInputs* in) {
  WeightOptions& w = in->weights;
  w.crossover_low_hz = r.crossover_low_hz();
  w.crossover_high_hz = r.crossover_high_hz();
  w.damping_band_high_hz = r.damping_band_high_hz();
  if (Status s = CheckFrequency("crossover_low_hz", w.crossover_low_hz, false); !s.ok()) return s;
  if (Status s = CheckFrequency("crossover_high_hz", w.crossover_high_hz, false); !s.ok()) return s;
  if (Status s = CheckFrequency("damping_band_high_hz", w.damping_band_high_hz, false); !s.ok())
    return s;
  if (!(w.crossover_low_hz < w.crossover_high_hz))
    return InvalidArgument("crossover_low_hz",
                           Format("f_1 = %g Hz is not below f_2 = crossover_high_hz = %g Hz",
                                  w.crossover_low_hz, w.crossover_high_hz));
  if (!(w.crossover_high_hz < w.damping_band_high_hz))
    return InvalidArgument("damping_band_high_hz",
                           Format("f_3 = %g Hz is not above f_2 = crossover_high_hz = %g Hz",
                                  w.damping_band_high_hz, w.crossover_high_hz));
  if (Status s = CheckFrequency("crossover_hz", r.crossover_hz(), true); !s.ok()) return s;
  w.crossover_hz = r.crossover_hz() > 0.0 ? r.crossover_hz() : w.crossover_high_hz;
  if (w.crossover_hz < w.crossover_low_hz || w.crossover_hz > w.crossover_high_hz)
    return InvalidArgument("crossover_hz",
                           Format("%g Hz is outside [f_1, f_2] = [%g, %g] Hz", w.crossover_hz,
                                  w.crossover_low_hz, w.crossover_high_hz));
  if (Status s = CheckFrequency("rolloff_hz", r.rolloff_hz(), true); !s.ok()) return s;
  w.rolloff_hz = r.rolloff_hz() > 0.0 ? r.rolloff_hz() : 2.0 * w.damping_band_high_hz;
  if (!(w.rolloff_hz > w.damping_band_high_hz))
    return InvalidArgument("rolloff_hz", Format("%g Hz is not above f_3 = %g Hz: the roll-off "
                                                "would take the derivative action away",
                                                w.rolloff_hz, w.damping_band_high_hz));
  if (!std::isfinite(r.derivative_gain()) || r.derivative_gain() < 0.0)
    return InvalidArgument("derivative_gain", Format("%g is not >= 0", r.derivative_gain()));
  w.derivative_gain = OrDefault(r.derivative_gain(), kDefaults.derivative_gain);
  in->performance_low_hz =
      r.performance_low_hz() > 0.0 ? r.performance_low_hz() : w.crossover_high_hz;
  in->performance_high_hz =
      r.performance_high_hz() > 0.0 ? r.performance_high_hz() : w.damping_band_high_hz;
  if (Status s = CheckFrequency("performance_low_hz", in->performance_low_hz, false); !s.ok())
    return s;
  if (!std::isfinite(in->performance_high_hz) ||
      !(in->performance_high_hz > in->performance_low_hz))
    return InvalidArgument("performance_high_hz",
                           Format("%g Hz is not above performance_low_hz %g Hz",
                                  in->performance_high_hz, in->performance_low_hz));
  return {};
}

Status ReadSampling(const v1::LoopShapingRequest& r, DesignInputs* in) {
  in->sample_time_s = r.sample_time_s();
  if (!std::isfinite(in->sample_time_s) || in->sample_time_s < 0.0)
    return InvalidArgument("sample_time_s", Format("%g is not >= 0 [s]", in->sample_time_s));
  const double ts = in->sample_time_s;
  if (Status s = CheckBelowNyquist("damping_band_high_hz", in->weights.damping_band_high_hz, ts);
      !s.ok())
    return s;
  if (Status s = CheckBelowNyquist("rolloff_hz", in->weights.rolloff_hz, ts); !s.ok()) return s;
  if (Status s = CheckBelowNyquist("performance_high_hz", in->performance_high_hz, ts); !s.ok())
    return s;
  if (Status s = CheckFrequency("prewarp_hz", r.prewarp_hz(), true); !s.ok()) return s;
  in->prewarp_hz = r.prewarp_hz() > 0.0 ? r.prewarp_hz() : in->weights.crossover_hz;
  if (Status s = CheckBelowNyquist("prewarp_hz", in->prewarp_hz, ts); !s.ok()) return s;
  in->max_biquad_order =
      static_cast<int>(OrDefault(r.max_biquad_order(), kDefaults.max_biquad_order));
  return {};
}

Status ReadSynthesis(const v1::LoopShapingRequest& r, DesignInputs* in) {
  const double factor = OrDefault(r.gamma_factor(), kDefaults.gamma_factor);
  if (!std::isfinite(factor) || !(factor > 1.0))
    return InvalidArgument("gamma_factor",
                           Format("%g is not > 1 (the central controller at gamma_min itself is "
                                  "singular; 1.1 is the usual choice)",
                                  factor));
  in->ncf.gamma_factor = factor;
  const double ratio = OrDefault(r.assumption10_max_ratio(), kDefaults.assumption10_max_ratio);
  if (!std::isfinite(ratio) || !(ratio > 0.0))
    return InvalidArgument("assumption10_max_ratio", Format("%g is not > 0", ratio));
  in->assumption10_max_ratio = ratio;
  return {};
}

Status ReadGridAndMeasurement(const v1::LoopShapingRequest& r, DesignInputs* in) {
  const int n = in->plant.n;
  if (!r.freq_hz().empty()) {
    in->freq_hz = Eigen::Map<const Eigen::ArrayXd>(r.freq_hz().data(), r.freq_hz_size());
    if (Status s = frf::ValidateGrid(in->freq_hz, "freq_hz"); !s.ok()) return s;
    if (in->sample_time_s > 0.0 && !(in->freq_hz.maxCoeff() < 0.5 / in->sample_time_s))
      return CheckBelowNyquist(Format("freq_hz[%d]", r.freq_hz_size() - 1), in->freq_hz.maxCoeff(),
                               in->sample_time_s);
  }
  if (r.has_measured()) {
    StatusOr<frf::Frf> m = frf::FromProto(r.measured());
    if (!m.ok()) return m.status().WithFieldPrefix("measured");
    if (m->outputs != n || m->inputs != n)
      return InvalidArgument("measured", Format("is %d x %d, the modal plant is %d x %d",
                                                m->outputs, m->inputs, n, n));
    if (m->sample_time_s > 0.0 && !(m->freq_hz.maxCoeff() <= 0.5 / m->sample_time_s * (1 + 1e-9)))
      return InvalidArgument("measured.freq_hz", "runs above the Nyquist frequency of the data");
    in->measured = std::move(*m);
  }
  return {};
}

}  // namespace

StatusOr<DesignInputs> ReadRequest(const v1::LoopShapingRequest& request) {
  DesignInputs in;
  StatusOr<ModalPlant> plant = ReadModalPlant(request.modes(), "modes");
  if (!plant.ok()) return plant.status();
  in.plant = std::move(*plant);
  const int n = in.plant.n;
  if (request.output_names_size() != 0 && request.output_names_size() != n)
    return InvalidArgument("output_names",
                           Format("%d names for %d outputs", request.output_names_size(), n));
  if (request.input_names_size() != 0 && request.input_names_size() != n)
    return InvalidArgument("input_names",
                           Format("%d names for %d inputs", request.input_names_size(), n));
  in.output_names = Names(request.output_names(), n, "y");
  in.input_names = Names(request.input_names(), n, "u");
  if (Status s = ReadBands(request, &in); !s.ok()) return s;
  if (Status s = ReadSampling(request, &in); !s.ok()) return s;
  if (Status s = ReadSynthesis(request, &in); !s.ok()) return s;
  if (Status s = ReadGridAndMeasurement(request, &in); !s.ok()) return s;
  return in;
}

}  // namespace servotune::loop_shaping
