// frf_uff58.h: UFF dataset 58 / 58b files written from the specification by make_uff58.py
// (Fortran and C number formats, both byte orders, single and double precision, even and uneven
// abscissa) read exactly; malformed files rejected naming the dataset, record and field; the
// writer's files read back exactly to the digits it prints (58b: every bit).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/frf_uff58.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/common.pb.h"

namespace servotune::frf {
namespace {

const std::string kData = std::string(FORMATS_DATA) + "/uff/";

Frf Expected(const std::string& name) {
  v1::FrequencyResponse proto;
  Status s = ReadJsonFile(kData + name + ".expected.json", &proto);
  EXPECT_TRUE(s.ok()) << s.ToString();
  StatusOr<Frf> frf = FromProto(proto);
  EXPECT_TRUE(frf.ok()) << frf.status().ToString();
  return *frf;
}

void ExpectSameFrf(const Frf& actual, const Frf& expected) {
  ASSERT_EQ(actual.outputs, expected.outputs);
  ASSERT_EQ(actual.inputs, expected.inputs);
  ASSERT_EQ(actual.points(), expected.points());
  for (int k = 0; k < actual.points(); ++k) EXPECT_EQ(actual.freq_hz[k], expected.freq_hz[k]) << k;
  for (int k = 0; k < actual.points(); ++k) {
    for (int c = 0; c < actual.values.cols(); ++c) {
      EXPECT_EQ(actual.values(k, c), expected.values(k, c)) << "k " << k << " column " << c;
    }
  }
  EXPECT_EQ(actual.output_names, expected.output_names);
  EXPECT_EQ(actual.input_names, expected.input_names);
  EXPECT_EQ(actual.output_units, expected.output_units);
  EXPECT_EQ(actual.input_units, expected.input_units);
  ASSERT_EQ(actual.coherence.size(), expected.coherence.size());
  if (expected.coherence.size() > 0) {
    EXPECT_TRUE((actual.coherence == expected.coherence).all());
  }
  EXPECT_EQ(actual.sample_time_s, 0.0);
}

class GoodFile : public ::testing::TestWithParam<const char*> {};

TEST_P(GoodFile, ReadsExactlyWhatThePrintedTextSays) {
  StatusOr<Frf> frf = ReadUff58(kData + GetParam() + ".uff");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  ExpectSameFrf(*frf, Expected(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(Uff58, GoodFile,
                         ::testing::Values("ascii_fortran", "ascii_c", "ascii_even_single",
                                           "binary_le_double", "binary_be_single_even"));

TEST(Uff58, EvenGridFromZeroDropsTheDcPoint) {
  StatusOr<Frf> frf = ReadUff58(kData + "ascii_even_single.uff");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  EXPECT_EQ(frf->points(), 39);  // 0, 1.25, ..., 48.75 Hz without 0
  EXPECT_EQ(frf->freq_hz[0], 1.25);
  EXPECT_EQ(frf->output_names, (std::vector<std::string>{"101:+Z", "102:-Y"}));
  EXPECT_EQ(frf->input_names, (std::vector<std::string>{"201:+Z", "7"}));
  EXPECT_EQ(frf->output_units, (std::vector<std::string>{"m", "m"}));
  EXPECT_EQ(frf->input_units, (std::vector<std::string>{"N", "N"}));
}

struct BadFile {
  const char* file;
  const char* field;    // Status::field
  const char* message;  // a part of the message
};

class MalformedFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(MalformedFile, IsRejectedNamingRecordAndField) {
  const BadFile& bad = GetParam();
  StatusOr<Frf> frf = ReadUff58(kData + bad.file + ".uff");
  ASSERT_FALSE(frf.ok());
  EXPECT_EQ(frf.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(frf.status().field(), bad.field) << frf.status().ToString();
  EXPECT_NE(frf.status().message().find(bad.message), std::string::npos) << frf.status().ToString();
  EXPECT_NE(frf.status().message().find(bad.file), std::string::npos)  // the file is named
      << frf.status().ToString();
}

INSTANTIATE_TEST_SUITE_P(
    Uff58, MalformedFile,
    ::testing::Values(
        BadFile{"bad_truncated", "dataset58[1].record12", "the file ends inside record 12"},
        BadFile{"bad_truncated_header", "dataset58[1].record8", "the file ends inside record 8"},
        BadFile{"bad_function_type", "dataset58[2].record6.field1", "2 (auto spectrum)"},
        BadFile{"bad_mismatched_records", "dataset58[2].record7.field2",
                "30; dataset 58 #1 has 40"},
        BadFile{"bad_count", "dataset58[1].record12",
                "record 12 has 120 values; record 7 field 2 says 41 points"},
        BadFile{"bad_nan", "dataset58[1].record12", "point 18, real part: nan"},
        BadFile{"bad_real_frf", "dataset58[1].record7.field1", "needs complex values"},
        BadFile{"bad_missing_entry", "dataset58", "no FRF of response 102:-Y against reference 7"},
        BadFile{"bad_binary_bytes", "dataset58[1].header.field4", "is 968; 40 points"},
        BadFile{"bad_binary_truncated", "dataset58[1].record12", "the file ends inside record 12"}),
    [](const auto& info) { return std::string(info.param.file); });

// What a number printed with printf's %<w>.<d>E reads back as.
double Printed(double x, const char* format) {
  return std::strtod(Format(format, x).c_str(), nullptr);
}

TEST(Uff58, AsciiRoundTripIsExactToThePrintedDigits) {
  Frf frf = Expected("binary_le_double");
  frf.name = "stage";
  StatusOr<std::string> text = Uff58Text(frf, Uff58Encoding::kAscii);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  StatusOr<Frf> back = ParseUff58(*text, "written.uff");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  Frf printed = frf;
  for (int k = 0; k < frf.points(); ++k) {
    printed.freq_hz[k] = Printed(frf.freq_hz[k], "%13.5E");
    for (int c = 0; c < frf.values.cols(); ++c) {
      printed.values(k, c) = {Printed(frf.values(k, c).real(), "%20.12E"),
                              Printed(frf.values(k, c).imag(), "%20.12E")};
      printed.coherence(k, c) = Printed(frf.coherence(k, c), "%20.12E");
    }
  }
  ExpectSameFrf(*back, printed);
}

TEST(Uff58, BinaryRoundTripKeepsEveryBit) {
  Frf frf = Expected("ascii_fortran");
  StatusOr<std::string> text = Uff58Text(frf, Uff58Encoding::kBinary);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  StatusOr<Frf> back = ParseUff58(*text, "written.uff");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameFrf(*back, frf);
}

TEST(Uff58, NamesThatAreNotDofsBecomeNodeNumbers) {
  Frf frf(Eigen::ArrayXd::LinSpaced(5, 1.0, 5.0), 2, 1);
  frf.values.setConstant(Complex(1.0, -2.0));
  frf.output_names = {"x", "y"};
  frf.input_names = {"Fx"};
  StatusOr<std::string> text = Uff58Text(frf, Uff58Encoding::kAscii);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  StatusOr<Frf> back = ParseUff58(*text, "written.uff");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->output_names, (std::vector<std::string>{"1", "2"}));
  EXPECT_EQ(back->input_names, (std::vector<std::string>{"1"}));
  EXPECT_TRUE(back->output_units.empty());
}

}  // namespace
}  // namespace servotune::frf
