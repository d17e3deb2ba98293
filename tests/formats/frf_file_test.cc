// frf_file.h: every FRF format behind one reader and writer, chosen by extension or content; a
// round trip through each writer is exact (ASCII UFF: to its printed digits).
#include "servotune/formats/frf_file.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "servotune/formats/message_file.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/common.pb.h"

namespace servotune::formats {
namespace {

const std::string kData = FORMATS_DATA;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "servotune_frf_file_" + std::to_string(::getpid()) + "_" + name;
}

frf::Frf Stage() {
  StatusOr<frf::Frf> frf = ReadFrfFile(kData + "/mat/v5_frd_hz_compressed.mat");
  EXPECT_TRUE(frf.ok()) << frf.status().ToString();
  return *frf;
}

TEST(FrfFile, EachFormatIsFoundByExtensionAndContent) {
  EXPECT_EQ(*DetectFrfFormat(kData + "/uff/ascii_c.uff"), FrfFormat::kUff);
  EXPECT_EQ(*DetectFrfFormat(kData + "/mat/v73_plain.mat"), FrfFormat::kMat);
  EXPECT_EQ(*DetectFrfFormat(std::string(SERVOTUNE_SOURCE_DIR) + "/tests/data/frf/stage_2x2.csv"),
            FrfFormat::kCsv);
  // Without an extension the first bytes decide.
  const std::string plain = TempPath("measurement");
  std::filesystem::copy_file(kData + "/uff/ascii_c.uff", plain,
                             std::filesystem::copy_options::overwrite_existing);
  StatusOr<frf::Frf> frf = ReadFrfFile(plain);
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  EXPECT_EQ(frf->outputs, 2);
  std::filesystem::remove(plain);
  EXPECT_FALSE(FrfFormatFromName("xls").ok());
  EXPECT_EQ(FrfFormatFromName("xls").status().field(), "--to");
}

TEST(FrfFile, ExactRoundTripThroughEveryLosslessFormat) {
  const frf::Frf frf = Stage();
  for (FrfFormat format : {FrfFormat::kJson, FrfFormat::kProtoBinary, FrfFormat::kCsv,
                           FrfFormat::kUffBinary, FrfFormat::kMat, FrfFormat::kMat73}) {
    SCOPED_TRACE(FrfFormatName(format));
    const std::string ext = format == FrfFormat::kJson          ? ".json"
                            : format == FrfFormat::kProtoBinary ? ".pb"
                            : format == FrfFormat::kCsv         ? ".csv"
                            : format == FrfFormat::kUffBinary   ? ".uff"
                                                                : ".mat";
    const std::string path = TempPath(std::string(FrfFormatName(format)) + ext);
    Status s = WriteFrfFile(path, frf, format);
    ASSERT_TRUE(s.ok()) << s.ToString();
    StatusOr<frf::Frf> back = ReadFrfFile(path);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_TRUE((back->freq_hz == frf.freq_hz).all());
    EXPECT_TRUE((back->values == frf.values).all());
    std::filesystem::remove(path);
  }
}

TEST(FrfFile, AsciiUffKeepsThePrintedDigits) {
  const frf::Frf frf = Stage();
  const std::string path = TempPath("ascii.uff");
  ASSERT_TRUE(WriteFrfFile(path, frf, FrfFormat::kUff).ok());
  StatusOr<frf::Frf> back = ReadFrfFile(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  for (int k = 0; k < frf.points(); ++k) {
    EXPECT_EQ(back->freq_hz[k], std::strtod(Format("%13.5E", frf.freq_hz[k]).c_str(), nullptr));
    EXPECT_EQ(back->values(k, 1).imag(),
              std::strtod(Format("%20.12E", frf.values(k, 1).imag()).c_str(), nullptr));
  }
  EXPECT_EQ(back->output_units, frf.output_units);
  std::filesystem::remove(path);
}

TEST(MessageFile, BinaryAndJsonByExtension) {
  v1::FrequencyResponse proto;
  frf::ToProto(Stage(), &proto);
  for (const char* ext : {".pb", ".json"}) {
    const std::string path = TempPath(std::string("message") + ext);
    ASSERT_TRUE(WriteMessageFile(path, proto).ok());
    v1::FrequencyResponse back;
    Status s = ReadMessageFile(path, &back);
    ASSERT_TRUE(s.ok()) << s.ToString();
    google::protobuf::util::MessageDifferencer diff;
    std::string report;
    diff.ReportDifferencesToString(&report);
    EXPECT_TRUE(diff.Compare(back, proto)) << ext << ": " << report.substr(0, 2000);
    std::filesystem::remove(path);
  }
}

}  // namespace
}  // namespace servotune::formats
