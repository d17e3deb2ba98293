// mat_frf.h: .mat files written by scipy.io.savemat (v5) and by h5py in MATLAB's v7.3 layout
// (make_mat.py) read exactly; malformed ones rejected naming the variable and MATLAB subscript;
// files servotune writes read back exactly here and by scipy / h5py (check_mat.py).
#include "servotune/formats/mat_frf.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "servotune/sdk/json.h"
#include "servotune/v1/common.pb.h"

namespace servotune::formats {
namespace {

const std::string kData = std::string(FORMATS_DATA) + "/mat/";

frf::Frf Expected(const std::string& name) {
  v1::FrequencyResponse proto;
  Status s = ReadJsonFile(kData + name + ".expected.json", &proto);
  EXPECT_TRUE(s.ok()) << s.ToString();
  StatusOr<frf::Frf> frf = frf::FromProto(proto);
  EXPECT_TRUE(frf.ok()) << frf.status().ToString();
  return *frf;
}

void ExpectSameFrf(const frf::Frf& a, const frf::Frf& e) {
  ASSERT_EQ(a.outputs, e.outputs);
  ASSERT_EQ(a.inputs, e.inputs);
  ASSERT_EQ(a.points(), e.points());
  EXPECT_TRUE((a.freq_hz == e.freq_hz).all());
  EXPECT_TRUE((a.values == e.values).all());
  EXPECT_EQ(a.sample_time_s, e.sample_time_s);
  EXPECT_EQ(a.output_names, e.output_names);
  EXPECT_EQ(a.input_names, e.input_names);
  EXPECT_EQ(a.output_units, e.output_units);
  EXPECT_EQ(a.input_units, e.input_units);
}

struct GoodMat {
  const char* file;
  const char* variable;
};

class GoodMatFile : public ::testing::TestWithParam<GoodMat> {};

TEST_P(GoodMatFile, ReadsExactly) {
  StatusOr<frf::Frf> frf = ReadMatFrf(kData + GetParam().file + ".mat", {GetParam().variable, ""});
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  ExpectSameFrf(*frf, Expected(GetParam().file));
}

INSTANTIATE_TEST_SUITE_P(
    Mat, GoodMatFile,
    ::testing::Values(GoodMat{"v5_frd_struct", ""}, GoodMat{"v5_frd_struct", "sys"},
                      GoodMat{"v5_frd_hz_compressed", ""}, GoodMat{"v5_top_level", ""},
                      GoodMat{"v5_plain", "H,f"}, GoodMat{"v5_siso_vector", "H,f"},
                      GoodMat{"v73_frd_struct", ""}, GoodMat{"v73_plain", "H,f"}),
    [](const auto& info) {
      return std::string(info.param.file) + (info.param.variable[0] ? "_named" : "");
    });

TEST(Mat, FrequencyUnitCanBeOverridden) {
  // v5_plain's f is in Hz; read as rad/s it is 2 pi times lower.
  StatusOr<frf::Frf> frf = ReadMatFrf(kData + "v5_plain.mat", {"H,f", "rad/s"});
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  const frf::Frf e = Expected("v5_plain");
  EXPECT_NEAR(frf->freq_hz[7], e.freq_hz[7] / (2 * EIGEN_PI), 1e-12 * e.freq_hz[7]);
}

struct BadMat {
  const char* file;
  const char* variable;
  const char* field;
  const char* message;
};

class MalformedMatFile : public ::testing::TestWithParam<BadMat> {};

TEST_P(MalformedMatFile, IsRejectedNamingTheVariable) {
  const BadMat& bad = GetParam();
  StatusOr<frf::Frf> frf = ReadMatFrf(kData + bad.file + ".mat", {bad.variable, ""});
  ASSERT_FALSE(frf.ok());
  EXPECT_EQ(frf.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(frf.status().field(), bad.field) << frf.status().ToString();
  EXPECT_NE(frf.status().message().find(bad.message), std::string::npos) << frf.status().ToString();
}

INSTANTIATE_TEST_SUITE_P(
    Mat, MalformedMatFile,
    ::testing::Values(
        BadMat{"bad_nan", "", "sys.ResponseData(2,3,17)", "nan"},
        BadMat{"bad_lengths", "", "sys.ResponseData", "has 50 points (its last dimension)"},
        BadMat{"bad_frequency", "", "sys.Frequency(31)", "is not greater than the previous"},
        BadMat{"bad_unit", "", "sys.FrequencyUnit", "'furlongs' is not a frequency unit"},
        BadMat{"bad_no_frd", "", "--var", "H (complex double 2x3x60), f (double 1x60)"},
        BadMat{"bad_no_frd", "H", "--var", "H is complex double 2x3x60, not a struct"},
        BadMat{"bad_no_frd", "H,g", "--var", "no variable 'g'"},
        BadMat{"bad_not_mat", "", "", "is not a MATLAB .mat file"}),
    [](const auto& info) {
      std::string name = std::string(info.param.file) + "_" + info.param.variable;
      for (char& c : name) {
        if (c == ',') c = '_';
      }
      return name;
    });

class WrittenMat : public ::testing::TestWithParam<MatVersion> {};

TEST_P(WrittenMat, ReadsBackExactlyHereAndInScipyOrH5py) {
  const frf::Frf frf = Expected("v5_frd_hz_compressed");  // names, units and a sample time
  const std::string path = ::testing::TempDir() + "servotune_written_" +
                           std::to_string(::getpid()) +
                           (GetParam() == MatVersion::kV73 ? "_v73.mat" : "_v5.mat");
  Status s = WriteMatFrf(path, frf, {GetParam(), "G"});
  ASSERT_TRUE(s.ok()) << s.ToString();
  StatusOr<frf::Frf> back = ReadMatFrf(path, {});
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSameFrf(*back, frf);
  const std::string check = "/usr/bin/python3 " + std::string(FORMATS_SOURCE) + "/check_mat.py " +
                            path + " G " + kData + "v5_frd_hz_compressed.expected.json";
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Mat, WrittenMat, ::testing::Values(MatVersion::kV5, MatVersion::kV73),
                         [](const auto& info) {
                           return std::string(info.param == MatVersion::kV73 ? "v73" : "v5");
                         });

}  // namespace
}  // namespace servotune::formats
