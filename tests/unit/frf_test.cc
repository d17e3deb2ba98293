// frf.h and json.h: validation (every malformed-input class names its field), proto and JSON
// round trips, interpolation against analytic responses, and the matrix helpers against
// hand-computed products.
#include "servotune/sdk/frf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "servotune/sdk/json.h"
#include "servotune/v1/common.pb.h"

namespace servotune::frf {
namespace {

using namespace std::complex_literals;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A valid 2x3 FRF on a 20-point grid 1..20 Hz, with distinct values everywhere.
Frf Sample(int points = 20, int outputs = 2, int inputs = 3) {
  Frf frf(Eigen::ArrayXd::LinSpaced(points, 1.0, points), outputs, inputs);
  for (int k = 0; k < points; ++k)
    for (int c = 0; c < outputs * inputs; ++c)
      frf.values(k, c) = Complex(1.0 + k + 0.1 * c, -0.5 * k + c);
  return frf;
}

void ExpectInvalid(const Status& s, const std::string& field, const std::string& message_part) {
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_EQ(s.field(), field) << s.ToString();
  EXPECT_NE(s.message().find(message_part), std::string::npos) << s.ToString();
}

// ---------------------------------------------------------------------------------------------
// Validation

TEST(FrfValidate, AcceptsAValidFrf) { EXPECT_TRUE(Validate(Sample()).ok()); }

TEST(FrfValidate, RejectsBadSizes) {
  Frf frf = Sample();
  frf.values.conservativeResize(19, Eigen::NoChange);
  ExpectInvalid(Validate(frf), "values", "19 x 6, expected 20 x 6");

  frf = Sample();
  frf.inputs = 2;  // values still has 6 columns
  ExpectInvalid(Validate(frf), "values", "expected 20 x 4");

  frf = Sample();
  frf.outputs = 0;
  ExpectInvalid(Validate(frf), "outputs", "0, expected >= 1");

  frf = Sample();
  frf.inputs = -1;
  ExpectInvalid(Validate(frf), "inputs", "-1, expected >= 1");

  frf = Sample();
  frf.output_names = {"y1"};
  ExpectInvalid(Validate(frf), "output_names", "1 names, expected 0 or 2");

  frf = Sample();
  frf.input_names = {"a", "b", "c", "d"};
  ExpectInvalid(Validate(frf), "input_names", "4 names, expected 0 or 3");
}

TEST(FrfValidate, RejectsNonFiniteValuesNamingTheEntry) {
  Frf frf = Sample();
  frf.values(3, frf.column(0, 1)) = Complex(kNaN, 0.0);
  ExpectInvalid(Validate(frf), "re[k=3][out=0][in=1]", "NaN is not finite");

  frf = Sample();
  frf.values(7, frf.column(1, 2)) = Complex(1.0, -kInf);
  ExpectInvalid(Validate(frf), "im[k=7][out=1][in=2]", "-Infinity is not finite");

  // The first offender in proto order [k][out][in] is reported.
  frf = Sample();
  frf.values(9, frf.column(0, 0)) = Complex(kInf, 0.0);
  frf.values(4, frf.column(1, 0)) = Complex(0.0, kNaN);
  ExpectInvalid(Validate(frf), "im[k=4][out=1][in=0]", "NaN");
}

TEST(FrfValidate, RejectsNonIncreasingFrequencies) {
  Frf frf = Sample();
  frf.freq_hz = Eigen::ArrayXd::LinSpaced(20, 4.5, 14.0);  // f_16 = 12.5
  frf.freq_hz[17] = 12.5;
  const Status s = Validate(frf);
  ExpectInvalid(s, "freq_hz[17]", "12.5 is not greater than the previous 12.5");
  EXPECT_EQ(s.WithFieldPrefix("plant").ToString(),
            "invalid_argument: plant.freq_hz[17]: 12.5 is not greater than the previous 12.5");

  frf = Sample();
  frf.freq_hz[5] = 3.0;  // decreasing
  ExpectInvalid(Validate(frf), "freq_hz[5]", "3 is not greater than the previous 5");
}

TEST(FrfValidate, RejectsNonPositiveAndNonFiniteFrequencies) {
  Frf frf = Sample();
  frf.freq_hz[0] = 0.0;
  ExpectInvalid(Validate(frf), "freq_hz[0]", "0 is not positive");

  frf = Sample();
  frf.freq_hz[0] = -1.0;
  ExpectInvalid(Validate(frf), "freq_hz[0]", "-1 is not positive");

  frf = Sample();
  frf.freq_hz[2] = kNaN;
  ExpectInvalid(Validate(frf), "freq_hz[2]", "NaN is not finite");

  frf = Sample();
  frf.freq_hz[19] = kInf;
  ExpectInvalid(Validate(frf), "freq_hz[19]", "Infinity is not finite");
}

TEST(FrfValidate, RejectsAnEmptyGrid) {
  Frf frf(Eigen::ArrayXd(0), 1, 1);
  ExpectInvalid(Validate(frf), "freq_hz", "empty grid");
  ExpectInvalid(Validate(Frf()), "outputs", "expected >= 1");
}

TEST(FrfValidate, RejectsBadSampleTimeAndCoherence) {
  Frf frf = Sample();
  frf.sample_time_s = -0.25;
  ExpectInvalid(Validate(frf), "sample_time_s", "-0.25 is negative");
  frf.sample_time_s = kNaN;
  ExpectInvalid(Validate(frf), "sample_time_s", "NaN is not finite");

  frf = Sample();
  frf.coherence = Eigen::ArrayXXd::Constant(20, 6, 0.9);
  EXPECT_TRUE(Validate(frf).ok());
  frf.coherence(2, frf.column(1, 1)) = 1.5;
  ExpectInvalid(Validate(frf), "coherence[k=2][out=1][in=1]", "1.5 is outside [0, 1]");
  frf.coherence = Eigen::ArrayXXd::Constant(20, 5, 0.9);
  ExpectInvalid(Validate(frf), "coherence", "20 x 5, expected 20 x 6 or empty");
}

TEST(FrfSameGrid, RejectsMismatchedGrids) {
  const Frf plant = Sample();
  Frf controller = Sample();
  EXPECT_TRUE(SameGrid(plant, controller, "plant", "controller").ok());

  controller.freq_hz[5] *= 1.0 + 1e-12;  // within the relative 1e-9
  EXPECT_TRUE(SameGrid(plant, controller, "plant", "controller").ok());

  controller.freq_hz[5] = 6.01;
  ExpectInvalid(SameGrid(plant, controller, "plant", "controller"), "controller.freq_hz[5]",
                "6.01 differs from plant.freq_hz[5] = 6");

  ExpectInvalid(SameGrid(plant, Sample(21), "plant", "controller"), "controller.freq_hz",
                "21 points, expected 20 as in plant.freq_hz");
}

// ---------------------------------------------------------------------------------------------
// Proto and JSON

v1::FrequencyResponse SampleProto(int points, int outputs, int inputs) {
  v1::FrequencyResponse proto;
  for (int k = 0; k < points; ++k) proto.add_freq_hz(10.0 * (k + 1));
  proto.set_outputs(outputs);
  proto.set_inputs(inputs);
  for (int n = 0; n < points * outputs * inputs; ++n) {
    proto.add_re(n);
    proto.add_im(-0.5 * n);
  }
  return proto;
}

TEST(FrfProto, ReadsRowMajorLayout) {
  // re/im[(k * outputs + o) * inputs + i], written by hand for a 3-point 2x2.
  const v1::FrequencyResponse proto = SampleProto(3, 2, 2);
  StatusOr<Frf> frf = FromProto(proto);
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  EXPECT_EQ(frf->outputs, 2);
  EXPECT_EQ(frf->inputs, 2);
  for (int k = 0; k < 3; ++k)
    for (int o = 0; o < 2; ++o)
      for (int i = 0; i < 2; ++i) {
        const double n = (k * 2 + o) * 2 + i;
        EXPECT_EQ(frf->entry(o, i)[k], Complex(n, -0.5 * n)) << k << o << i;
      }
  EXPECT_EQ(frf->at(2)(1, 0), Complex(10.0, -5.0));
}

TEST(FrfProto, RejectsBadSizesNamingTheProtoField) {
  v1::FrequencyResponse proto = SampleProto(4, 1, 3);
  proto.mutable_re()->RemoveLast();
  ExpectInvalid(FromProto(proto).status(), "re",
                "11 values, expected 12 = 4 points x 1 outputs x 3 inputs");

  proto = SampleProto(4, 1, 3);
  proto.add_im(1.0);
  ExpectInvalid(FromProto(proto).status(), "im", "13 values, expected 12 = 4 points");

  proto = SampleProto(4, 1, 3);
  proto.add_coherence(0.5);
  ExpectInvalid(FromProto(proto).status(), "coherence", "1 values, expected 0 or 12");

  proto = SampleProto(4, 1, 3);
  proto.set_outputs(0);
  ExpectInvalid(FromProto(proto).status(), "outputs", "0, expected >= 1");

  proto = SampleProto(4, 1, 3);
  proto.set_outputs(4000000000u);  // outputs*inputs*points overflows 32 bits
  ExpectInvalid(
      FromProto(proto).status(), "re",
      "12 values, expected 4 points x 4000000000 outputs x 3 inputs (more than 2^31 - 1)");

  proto = SampleProto(4, 1, 3);
  proto.set_inputs(2000000000u);
  ExpectInvalid(FromProto(proto).status(), "re",
                "expected 4 points x 1 outputs x 2000000000 inputs (more than 2^31 - 1)");

  proto = SampleProto(0, 1, 1);
  ExpectInvalid(FromProto(proto).status(), "freq_hz", "empty grid");

  proto = SampleProto(4, 1, 3);
  proto.add_output_names("y");
  proto.add_output_names("z");
  ExpectInvalid(FromProto(proto).status(), "output_names", "2 names, expected 0 or 1");
}

TEST(FrfProto, RunsTheValidator) {
  v1::FrequencyResponse proto = SampleProto(4, 2, 1);
  proto.set_freq_hz(2, 20.0);
  ExpectInvalid(FromProto(proto).status(), "freq_hz[2]", "20 is not greater than the previous 20");
  proto = SampleProto(4, 2, 1);
  proto.set_im(7, kNaN);  // k = 3, out = 1, in = 0
  ExpectInvalid(FromProto(proto).status(), "im[k=3][out=1][in=0]", "NaN is not finite");
}

TEST(FrfProto, RoundTrip) {
  Frf frf = Sample(7, 2, 3);
  frf.sample_time_s = 1.0 / 20000.0;
  frf.output_names = {"x", "y"};
  frf.input_names = {"fx", "fy", "rz"};
  frf.name = "stage";
  frf.coherence = Eigen::ArrayXXd::Random(7, 6).abs();
  v1::FrequencyResponse proto;
  ToProto(frf, &proto);
  ASSERT_EQ(proto.re_size(), 7 * 6);
  // Entry (o=1, i=2) at k=4 sits at (4*2 + 1)*3 + 2 = 29.
  EXPECT_EQ(proto.re(29), frf.values(4, frf.column(1, 2)).real());
  EXPECT_EQ(proto.im(29), frf.values(4, frf.column(1, 2)).imag());
  EXPECT_EQ(proto.coherence(29), frf.coherence(4, frf.column(1, 2)));

  StatusOr<Frf> back = FromProto(proto);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE((back->freq_hz == frf.freq_hz).all());
  EXPECT_TRUE((back->values == frf.values).all());
  EXPECT_TRUE((back->coherence == frf.coherence).all());
  EXPECT_EQ(back->sample_time_s, frf.sample_time_s);
  EXPECT_EQ(back->output_names, frf.output_names);
  EXPECT_EQ(back->input_names, frf.input_names);
  EXPECT_EQ(back->name, "stage");
}

TEST(FrfJson, RoundTripKeepsProtoFieldNames) {
  Frf frf = Sample(5, 1, 2);
  frf.values(2, 1) = Complex(0.1, -1e-300);  // awkward doubles survive the text form
  v1::FrequencyResponse proto;
  ToProto(frf, &proto);
  for (bool pretty : {true, false}) {
    StatusOr<std::string> json = ToJson(proto, pretty);
    ASSERT_TRUE(json.ok()) << json.status().ToString();
    EXPECT_NE(json->find("\"freq_hz\""), std::string::npos) << *json;
    // always_print_primitive_fields: sample_time_s = 0 is printed, not dropped.
    EXPECT_NE(json->find("\"sample_time_s\""), std::string::npos) << *json;
    EXPECT_EQ(json->find("freqHz"), std::string::npos);
    EXPECT_EQ(json->find("sampleTimeS"), std::string::npos);

    v1::FrequencyResponse parsed;
    ASSERT_TRUE(ParseJson(*json, &parsed).ok());
    StatusOr<Frf> back = FromProto(parsed);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_TRUE((back->values == frf.values).all());
    EXPECT_TRUE((back->freq_hz == frf.freq_hz).all());
  }
}

TEST(FrfJson, NonFiniteNumbersParseButFailValidation) {
  // "NaN" and "Infinity" are legal in the protobuf JSON mapping; the FRF validator rejects them.
  const std::string json = R"({"freq_hz": [1, 2], "outputs": 1, "inputs": 1,
                               "re": [1, "NaN"], "im": [0, 0]})";
  v1::FrequencyResponse proto;
  ASSERT_TRUE(ParseJson(json, &proto).ok());
  ExpectInvalid(FromProto(proto).status(), "re[k=1][out=0][in=0]", "NaN is not finite");

  const std::string json_inf = R"({"freq_hz": [1, "Infinity"], "outputs": 1, "inputs": 1,
                                   "re": [1, 2], "im": [0, 0]})";
  ASSERT_TRUE(ParseJson(json_inf, &proto).ok());
  ExpectInvalid(FromProto(proto).status(), "freq_hz[1]", "Infinity is not finite");
}

TEST(FrfJson, ParseErrorsCarryProtobufsMessage) {
  v1::FrequencyResponse proto;
  Status s = ParseJson(R"({"freq_hz": [1, 2], "outputs": )", &proto);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("servotune.v1.FrequencyResponse"), std::string::npos) << s.message();
  EXPECT_GT(s.message().size(),
            std::string("invalid JSON for servotune.v1.FrequencyResponse: ").size());

  s = ParseJson(R"({"freq": [1, 2]})", &proto);  // unknown field
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("freq"), std::string::npos) << s.message();

  s = ParseJson(R"({"outputs": "two"})", &proto);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("outputs"), std::string::npos) << s.message();
}

TEST(FrfJson, FilesRoundTripAndErrorsNameThePath) {
  const std::string path = std::string(SERVOTUNE_BINARY_DIR) + "/frf_test_roundtrip.json";
  v1::FrequencyResponse proto;
  ToProto(Sample(4, 2, 2), &proto);
  ASSERT_TRUE(WriteJsonFile(path, proto).ok());
  v1::FrequencyResponse read;
  const Status s = ReadJsonFile(path, &read);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(read.SerializeAsString(), proto.SerializeAsString());
  std::remove(path.c_str());

  const std::string missing = std::string(SERVOTUNE_BINARY_DIR) + "/no/such/file.json";
  const Status not_there = ReadJsonFile(missing, &read);
  EXPECT_EQ(not_there.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(not_there.message().find(missing), std::string::npos) << not_there.message();
  EXPECT_FALSE(WriteJsonFile(missing, proto).ok());
}

// ---------------------------------------------------------------------------------------------
// Interpolation

// H(s) = w0^2 / (s^2 + 2 zeta w0 s + w0^2), continuous time, s = j 2 pi f.
Eigen::ArrayXcd SecondOrder(const Eigen::ArrayXd& f, double f0_hz, double zeta) {
  const double w0 = 2.0 * EIGEN_PI * f0_hz;
  Eigen::ArrayXcd h(f.size());
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    const Complex s(0.0, 2.0 * EIGEN_PI * f[k]);
    h[k] = w0 * w0 / (s * s + 2.0 * zeta * w0 * s + w0 * w0);
  }
  return h;
}

Eigen::ArrayXd LogGrid(int points, double first_hz, double last_hz) {
  return Eigen::ArrayXd::LinSpaced(points, std::log10(first_hz), std::log10(last_hz))
      .unaryExpr([](double x) { return std::pow(10.0, x); });
}

TEST(FrfInterpolate, ExactOnASubsetOfTheGrid) {
  Frf frf = Sample(20, 2, 3);
  frf.coherence = Eigen::ArrayXXd::Random(20, 6).abs();
  Eigen::ArrayXd subset(7);
  for (int j = 0; j < 7; ++j) subset[j] = frf.freq_hz[3 * j];  // includes both ends
  StatusOr<Frf> out = Interpolate(frf, subset);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  for (int j = 0; j < 7; ++j)
    for (int c = 0; c < 6; ++c) {
      EXPECT_EQ(out->values(j, c), frf.values(3 * j, c)) << j << " " << c;
      EXPECT_EQ(out->coherence(j, c), frf.coherence(3 * j, c));
    }
}

TEST(FrfInterpolate, LightlyDampedSecondOrderFineOntoCoarse) {
  // Resonance at 50 Hz with 1 % damping: the peak is 50x and the phase swings by pi within about
  // +-0.5 Hz. Data on a fine log grid, read on a coarse log grid that misses the data points.
  const double f0 = 50.0, zeta = 0.01;
  Frf fine(LogGrid(20000, 1.0, 1000.0), 1, 1);
  fine.values.col(0) = SecondOrder(fine.freq_hz, f0, zeta);
  Eigen::ArrayXd coarse = LogGrid(337, 1.3, 900.0);
  coarse.tail(3) << 49.9, 50.0, 50.1;  // right on the peak too ...
  std::sort(coarse.data(), coarse.data() + coarse.size());
  StatusOr<Frf> out = Interpolate(fine, coarse);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  const Eigen::ArrayXcd exact = SecondOrder(coarse, f0, zeta);
  const double worst = ((out->values.col(0) - exact).abs() / exact.abs()).maxCoeff();
  EXPECT_LT(worst, 1e-3);
}

TEST(FrfInterpolate, PowerLawIsExact) {
  // |1/s^2| = (2 pi f)^-2 is a straight line in log-log and the phase is constant: log-magnitude
  // interpolation in log-frequency reproduces it however coarse the data (re/im would not).
  Frf coarse(LogGrid(5, 1.0, 1000.0), 1, 1);
  for (int k = 0; k < 5; ++k) {
    const Complex s(0.0, 2.0 * EIGEN_PI * coarse.freq_hz[k]);
    coarse.values(k, 0) = 1.0 / (s * s);
  }
  const Eigen::ArrayXd grid = LogGrid(101, 1.0, 1000.0);
  StatusOr<Frf> out = Interpolate(coarse, grid);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  for (int j = 0; j < grid.size(); ++j) {
    const Complex s(0.0, 2.0 * EIGEN_PI * grid[j]);
    const Complex exact = 1.0 / (s * s);
    EXPECT_LT(std::abs(out->values(j, 0) - exact), 1e-12 * std::abs(exact)) << grid[j];
  }
}

TEST(FrfInterpolate, UnwrapsPhaseAcrossThePiBoundary) {
  // A pure delay exp(-j 2 pi f tau) wraps its phase many times; between points closer than half a
  // turn the unwrapped phase is linear in f, so a midpoint in log f is reproduced closely.
  const double tau = 1e-3;
  Frf delay(Eigen::ArrayXd::LinSpaced(2000, 100.0, 2100.0), 1, 1);
  for (int k = 0; k < delay.points(); ++k)
    delay.values(k, 0) = std::exp(Complex(0.0, -2.0 * EIGEN_PI * delay.freq_hz[k] * tau));
  Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(300, 101.3, 2099.0);
  StatusOr<Frf> out = Interpolate(delay, grid);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  for (int j = 0; j < grid.size(); ++j) {
    const Complex exact = std::exp(Complex(0.0, -2.0 * EIGEN_PI * grid[j] * tau));
    EXPECT_LT(std::abs(out->values(j, 0) - exact), 1e-4) << grid[j];
  }
}

TEST(FrfInterpolate, RefusesExtrapolation) {
  const Frf frf = Sample(20);  // 1..20 Hz
  Eigen::ArrayXd grid(3);
  grid << 2.0, 10.0, 20.5;
  ExpectInvalid(Interpolate(frf, grid).status(), "freq_hz[2]",
                "20.5 is outside the data grid [1, 20] Hz");
  grid << 0.5, 10.0, 20.0;
  ExpectInvalid(Interpolate(frf, grid).status(), "freq_hz[0]", "0.5 is outside");
  grid << 1.0 - 1e-13, 10.0, 20.0 * (1 + 1e-13);  // rounding at the ends is clamped
  StatusOr<Frf> out = Interpolate(frf, grid);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  EXPECT_EQ(out->values(0, 0), frf.values(0, 0));
  EXPECT_EQ(out->values(2, 5), frf.values(19, 5));
  grid << 2.0, 2.0, 3.0;
  ExpectInvalid(Interpolate(frf, grid).status(), "freq_hz[1]", "not greater than the previous");
}

// ---------------------------------------------------------------------------------------------
// Matrix helpers

TEST(FrfMultiply, MatchesAHandComputed2x2Product) {
  // A = [1+2i 3; 0.5i -1], B = [2 -i; 1+i 4]:
  // AB = [(1+2i)2 + 3(1+i),  (1+2i)(-i) + 12;  0.5i*2 - (1+i),  0.5i(-i) - 4]
  //    = [5+7i, 14-i; -1, -3.5].
  // At the second point A is doubled and B tripled, so AB is 6x.
  Eigen::ArrayXd grid(2);
  grid << 10.0, 20.0;
  Frf a(grid, 2, 2), b(grid, 2, 2);
  Eigen::MatrixXcd ma(2, 2), mb(2, 2), expected(2, 2);
  ma << 1.0 + 2.0i, 3.0, 0.5i, -1.0;
  mb << 2.0, -1.0i, 1.0 + 1.0i, 4.0;
  expected << 5.0 + 7.0i, 14.0 - 1.0i, -1.0, -3.5;
  a.set(0, ma);
  b.set(0, mb);
  a.set(1, 2.0 * ma);
  b.set(1, 3.0 * mb);
  StatusOr<Frf> ab = Multiply(a, b);
  ASSERT_TRUE(ab.ok()) << ab.status().ToString();
  EXPECT_LT((ab->at(0) - expected).norm(), 1e-14);
  EXPECT_LT((ab->at(1) - 6.0 * expected).norm(), 1e-13);
}

TEST(FrfMultiply, NonSquareAndChecks) {
  Frf p = Sample(20, 2, 3), c = Sample(20, 3, 1);
  c.sample_time_s = 1e-4;
  StatusOr<Frf> l = Multiply(p, c);
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_EQ(l->outputs, 2);
  EXPECT_EQ(l->inputs, 1);
  EXPECT_EQ(l->sample_time_s, 1e-4);
  for (int k = 0; k < 20; k += 7)
    EXPECT_LT((l->at(k) - p.at(k) * c.at(k)).norm(), 1e-12 * (p.at(k) * c.at(k)).norm());

  ExpectInvalid(Multiply(p, Sample(20, 2, 2)).status(), "b.outputs", "2, expected 3 = a.inputs");
  ExpectInvalid(Multiply(p, Sample(19, 3, 1)).status(), "b.freq_hz", "19 points, expected 20");
}

TEST(FrfHelpers, IdentityAddDiagonalSubMatrix) {
  const Frf p = Sample(20, 2, 2);
  StatusOr<Frf> ip = Multiply(Identity(p.freq_hz, 2), p);
  ASSERT_TRUE(ip.ok());
  EXPECT_TRUE((ip->values == p.values).all());

  StatusOr<Frf> sum = Add(p, p);
  ASSERT_TRUE(sum.ok());
  EXPECT_TRUE((sum->values == 2.0 * p.values).all());
  ExpectInvalid(Add(p, Sample(20, 2, 3)).status(), "b", "2 x 3, expected 2 x 2");

  StatusOr<Frf> d = Diagonal(p.freq_hz, {p.entry(0, 0), p.entry(1, 1)});
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE((d->entry(0, 0) == p.entry(0, 0)).all());
  EXPECT_TRUE((d->entry(1, 1) == p.entry(1, 1)).all());
  EXPECT_TRUE((d->entry(0, 1) == Complex(0.0)).all());
  EXPECT_TRUE((d->entry(1, 0) == Complex(0.0)).all());
  ExpectInvalid(Diagonal(p.freq_hz, {p.entry(0, 0), Eigen::ArrayXcd::Ones(3)}).status(),
                "entries[1]", "3 points, expected 20");

  StatusOr<Frf> d2 = Diagonal({Entry(p, 0, 0), Entry(p, 1, 1)});
  ASSERT_TRUE(d2.ok());
  EXPECT_TRUE((d2->values == d->values).all());
  ExpectInvalid(Diagonal({Entry(p, 0, 0), p}).status(), "[1]", "2 x 2, expected 1 x 1");

  Frf named = Sample(20, 2, 3);
  named.output_names = {"x", "y"};
  named.input_names = {"a", "b", "c"};
  const Frf sub = SubMatrix(named, {1}, {2, 0});
  EXPECT_EQ(sub.outputs, 1);
  EXPECT_EQ(sub.inputs, 2);
  EXPECT_TRUE((sub.entry(0, 0) == named.entry(1, 2)).all());
  EXPECT_TRUE((sub.entry(0, 1) == named.entry(1, 0)).all());
  EXPECT_EQ(sub.output_names, std::vector<std::string>{"y"});
  EXPECT_EQ(sub.input_names, (std::vector<std::string>{"c", "a"}));
  EXPECT_TRUE(Validate(sub).ok());
}

TEST(FrfInverse, InvertsPerPointAndNamesSingularPoints) {
  for (int n : {1, 2, 3}) {
    Frf a(Eigen::ArrayXd::LinSpaced(10, 1.0, 10.0), n, n);
    a.values = Eigen::ArrayXXcd::Random(10, n * n);
    for (int d = 0; d < n; ++d) a.entry(d, d) += 3.0;  // well conditioned
    StatusOr<Frf> inv = Inverse(a);
    ASSERT_TRUE(inv.ok()) << inv.status().ToString();
    StatusOr<Frf> product = Multiply(a, *inv);
    ASSERT_TRUE(product.ok());
    const Frf eye = Identity(a.freq_hz, n);
    EXPECT_LT((product->values - eye.values).abs().maxCoeff(), 1e-13) << n;

    a.values.row(6).setConstant(Complex(1.0, 1.0));  // rank 1 at k = 6 for n >= 2
    if (n == 1) a.values(6, 0) = 0.0;                // zero for n = 1
    ExpectInvalid(Inverse(a).status(), "values[k=6]", "at 7 Hz is singular");
  }
  ExpectInvalid(Inverse(Sample(5, 2, 3)).status(), "outputs", "2 x 3 is not square");
}

}  // namespace
}  // namespace servotune::frf
