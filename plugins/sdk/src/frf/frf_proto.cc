// servotune.v1.FrequencyResponse <-> Frf. The proto holds re/im row-major [k][out][in], which is a
// K x (outputs*inputs) row-major matrix: mapped in place, then transposed into Frf's column-major
// K x (outputs*inputs) array in one pass.
#include <cstdint>
#include <limits>

#include "servotune/sdk/frf.h"
#include "servotune/v1/common.pb.h"

namespace servotune::frf {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowMajorMap = Eigen::Map<const RowMajorMatrix>;
using RowMajorMap = Eigen::Map<RowMajorMatrix>;

// "re: 11 values, expected 12 = 4 points x 1 outputs x 3 inputs". expected is 0 when the product
// does not fit in a repeated field (more than 2^31 - 1 values).
Status CheckSize(const char* field, int actual, std::uint64_t expected, int points,
                 std::uint32_t outputs, std::uint32_t inputs, bool may_be_empty) {
  if ((expected > 0 && static_cast<std::uint64_t>(actual) == expected) ||
      (may_be_empty && actual == 0))
    return Status::Ok();
  const std::string product = std::to_string(points) + " points x " + std::to_string(outputs) +
                              " outputs x " + std::to_string(inputs) + " inputs";
  return InvalidArgument(field, std::to_string(actual) + " values, expected " +
                                    (may_be_empty ? "0 or " : "") +
                                    (expected > 0 ? std::to_string(expected) + " = " + product
                                                  : product + " (more than 2^31 - 1)"));
}

}  // namespace

StatusOr<Frf> FromProto(const servotune::v1::FrequencyResponse& proto) {
  if (proto.outputs() < 1) return InvalidArgument("outputs", "0, expected >= 1");
  if (proto.inputs() < 1) return InvalidArgument("inputs", "0, expected >= 1");
  const int points = proto.freq_hz_size();
  if (points == 0) return InvalidArgument("freq_hz", "empty grid (at least one point needed)");
  // K * outputs * inputs in 64 bits: outputs * inputs < 2^64 cannot overflow; the product with K
  // is formed only when outputs * inputs < 2^31 (so it stays below 2^62).
  constexpr std::uint64_t kMaxValues = std::numeric_limits<int>::max();
  const std::uint64_t columns = std::uint64_t{proto.outputs()} * proto.inputs();
  std::uint64_t expected = 0;  // 0: more than a repeated field holds
  if (columns <= kMaxValues && columns * static_cast<std::uint64_t>(points) <= kMaxValues)
    expected = columns * static_cast<std::uint64_t>(points);
  const auto check = [&](const char* field, int actual, bool may_be_empty) {
    return CheckSize(field, actual, expected, points, proto.outputs(), proto.inputs(),
                     may_be_empty);
  };
  if (Status s = check("re", proto.re_size(), false); !s.ok()) return s;
  if (Status s = check("im", proto.im_size(), false); !s.ok()) return s;
  if (Status s = check("coherence", proto.coherence_size(), true); !s.ok()) return s;

  Frf frf;
  frf.outputs = static_cast<int>(proto.outputs());
  frf.inputs = static_cast<int>(proto.inputs());
  frf.freq_hz = Eigen::Map<const Eigen::ArrayXd>(proto.freq_hz().data(), points);
  const int n = frf.outputs * frf.inputs;
  frf.values.resize(points, n);
  frf.values.real() = ConstRowMajorMap(proto.re().data(), points, n).array();
  frf.values.imag() = ConstRowMajorMap(proto.im().data(), points, n).array();
  if (proto.coherence_size() > 0)
    frf.coherence = ConstRowMajorMap(proto.coherence().data(), points, n).array();
  frf.sample_time_s = proto.sample_time_s();
  frf.output_names.assign(proto.output_names().begin(), proto.output_names().end());
  frf.input_names.assign(proto.input_names().begin(), proto.input_names().end());
  frf.output_units.assign(proto.output_units().begin(), proto.output_units().end());
  frf.input_units.assign(proto.input_units().begin(), proto.input_units().end());
  frf.name = proto.name();
  if (Status s = Validate(frf); !s.ok()) return s;
  return frf;
}

void ToProto(const Frf& frf, servotune::v1::FrequencyResponse* proto) {
  proto->Clear();
  const int points = frf.points();
  const int n = static_cast<int>(frf.values.cols());
  proto->mutable_freq_hz()->Resize(points, 0.0);
  Eigen::Map<Eigen::ArrayXd>(proto->mutable_freq_hz()->mutable_data(), points) = frf.freq_hz;
  proto->set_outputs(static_cast<std::uint32_t>(frf.outputs));
  proto->set_inputs(static_cast<std::uint32_t>(frf.inputs));
  proto->mutable_re()->Resize(points * n, 0.0);
  proto->mutable_im()->Resize(points * n, 0.0);
  RowMajorMap(proto->mutable_re()->mutable_data(), points, n) = frf.values.real().matrix();
  RowMajorMap(proto->mutable_im()->mutable_data(), points, n) = frf.values.imag().matrix();
  if (frf.coherence.size() > 0) {
    proto->mutable_coherence()->Resize(points * n, 0.0);
    RowMajorMap(proto->mutable_coherence()->mutable_data(), points, n) = frf.coherence.matrix();
  }
  proto->set_sample_time_s(frf.sample_time_s);
  for (const std::string& s : frf.output_names) proto->add_output_names(s);
  for (const std::string& s : frf.input_names) proto->add_input_names(s);
  for (const std::string& s : frf.output_units) proto->add_output_units(s);
  for (const std::string& s : frf.input_units) proto->add_input_units(s);
  proto->set_name(frf.name);
}

}  // namespace servotune::frf
