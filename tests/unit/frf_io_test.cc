// frf_io.h: the CSV reader and writer. Round trips are bit-exact; malformed files are rejected
// with the file, line and column named; the real HDD benchmark file and a file written by numpy
// (tests/data/frf/make_stage_2x2.py) are read and checked against independent references.
#include "servotune/sdk/frf_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace servotune::frf {
namespace {

using namespace std::complex_literals;

const std::string kHddCase1 = "/work/shared/data/hdd_benchmark/frf_case1.csv";

void ExpectInvalid(const Status& s, const std::string& message_part) {
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find(message_part), std::string::npos) << s.ToString();
}

// A header and `rows` rows of a 2x3 file with channel names y<o>_u<i>; row r has f = r + 1.
std::string Csv2x3(int rows) {
  std::string text = "freq_hz";
  for (int o = 1; o <= 2; ++o)
    for (int i = 1; i <= 3; ++i) {
      const std::string name = "y" + std::to_string(o) + "_u" + std::to_string(i);
      text += "," + name + "_re," + name + "_im";
    }
  text += "\n";
  for (int r = 0; r < rows; ++r) {
    text += std::to_string(r + 1);
    for (int c = 0; c < 12; ++c) {
      text += ',';
      text += std::to_string(0.25 * c - r);
    }
    text += "\n";
  }
  return text;
}

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(FrfCsv, RoundTripIsBitExact) {
  Frf frf(Eigen::ArrayXd::LinSpaced(40, 0.1, 4.0), 2, 3);
  frf.values = Eigen::ArrayXXcd::Random(40, 6);
  // Doubles whose text forms are awkward: shortest round-trip text must bring every bit back.
  frf.values(0, 0) = Complex(0.1, 1.0 / 3.0);
  frf.values(1, 1) = Complex(5e-324, -1.7976931348623157e308);  // denormal, max
  frf.values(2, 2) = Complex(-0.0, 1e-300);
  frf.values(3, 3) = Complex(123456789012345678.0, -2.5e-17);
  frf.output_names = {"pzt_pos", "vcm"};  // '_' in output names is fine
  frf.input_names = {"u1", "u2", "u3"};
  StatusOr<std::string> text = FrfCsvText(frf);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  EXPECT_EQ(text->substr(0, text->find('\n')),
            "freq_hz,pzt_pos_u1_re,pzt_pos_u1_im,pzt_pos_u2_re,pzt_pos_u2_im,pzt_pos_u3_re,"
            "pzt_pos_u3_im,vcm_u1_re,vcm_u1_im,vcm_u2_re,vcm_u2_im,vcm_u3_re,vcm_u3_im");

  const std::string path = std::string(SERVOTUNE_BINARY_DIR) + "/frf_io_test_roundtrip.csv";
  ASSERT_TRUE(WriteFrfCsv(path, frf).ok());
  StatusOr<Frf> back = ReadFrfCsv(path, 1e-4);
  std::remove(path.c_str());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->outputs, 2);
  ASSERT_EQ(back->inputs, 3);
  EXPECT_TRUE((back->freq_hz == frf.freq_hz).all());
  for (int k = 0; k < 40; ++k)
    for (int c = 0; c < 6; ++c) {
      // Bitwise: == would also accept -0.0 for 0.0.
      const Complex a = back->values(k, c), b = frf.values(k, c);
      EXPECT_EQ(std::memcmp(&a, &b, sizeof(Complex)), 0) << k << " " << c << " " << a << " " << b;
    }
  EXPECT_EQ(back->output_names, frf.output_names);
  EXPECT_EQ(back->input_names, frf.input_names);
  EXPECT_EQ(back->sample_time_s, 1e-4);
}

TEST(FrfCsv, UnnamedMatrixUsesOneBasedIndices) {
  Frf frf(Eigen::ArrayXd::LinSpaced(3, 1.0, 3.0), 2, 2);
  frf.values = Eigen::ArrayXXcd::Random(3, 4);
  StatusOr<std::string> text = FrfCsvText(frf);
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(text->substr(0, text->find('\n')),
            "freq_hz,1_1_re,1_1_im,1_2_re,1_2_im,2_1_re,2_1_im,2_2_re,2_2_im");
  StatusOr<Frf> back = ParseFrfCsv(*text, "mem.csv");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE((back->values == frf.values).all());
  EXPECT_TRUE(back->output_names.empty());  // 1..n carries no information
  EXPECT_TRUE(back->input_names.empty());
}

TEST(FrfCsv, ReadsChannelsInAnyColumnOrder) {
  // im before re, entries out of row-major order; blank lines, comments, CRLF, blanks, '+'.
  const std::string text =
      "# stage, measured\r\n"
      "freq_hz, b_x_im, a_x_re, a_x_im, b_x_re\r\n"
      "\r\n"
      "10, 4, 1, 2, 3\r\n"
      "20,+8,5,6,7\r\n";
  StatusOr<Frf> frf = ParseFrfCsv(text, "mem.csv");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  EXPECT_EQ(frf->outputs, 2);
  EXPECT_EQ(frf->inputs, 1);
  EXPECT_EQ(frf->output_names, (std::vector<std::string>{"b", "a"}));  // order of first appearance
  EXPECT_EQ(frf->input_names, std::vector<std::string>{"x"});
  EXPECT_EQ(frf->entry(0, 0)[1], Complex(7.0, 8.0));  // b_x at 20 Hz
  EXPECT_EQ(frf->entry(1, 0)[0], Complex(1.0, 2.0));  // a_x at 10 Hz
}

TEST(FrfCsv, InputNamesWithUnderscoreSplitAtTheFirstWhenThatIsTheOnlyCompleteMatrix) {
  // Split at the last '_': outputs {x_f, x_g, y_f, y_g} x inputs {a, b}, half the entries missing;
  // split at the first: the complete {x, y} x {f_a, g_b}.
  const std::string text =
      "freq_hz,x_f_a_re,x_f_a_im,y_g_b_re,y_g_b_im,x_g_b_re,x_g_b_im,y_f_a_re,y_f_a_im\n"
      "1,1,0,2,0,3,0,4,0\n";
  StatusOr<Frf> frf = ParseFrfCsv(text, "mem.csv");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  EXPECT_EQ(frf->output_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(frf->input_names, (std::vector<std::string>{"f_a", "g_b"}));
  EXPECT_EQ(frf->entry(1, 1)[0], Complex(2.0));
  EXPECT_EQ(frf->entry(0, 1)[0], Complex(3.0));
  EXPECT_EQ(frf->entry(1, 0)[0], Complex(4.0));
}

TEST(FrfCsv, WriterRefusesNamesThatWouldNotReadBack) {
  Frf frf(Eigen::ArrayXd::LinSpaced(2, 1.0, 2.0), 2, 2);
  frf.output_names = {"x", "y"};
  frf.input_names = {"f_x", "fy"};
  Status s = FrfCsvText(frf).status();
  ExpectInvalid(s, "'f_x' holds '_'");
  EXPECT_EQ(s.field(), "input_names[0]");
  frf.input_names = {"fx", "fx"};
  EXPECT_EQ(FrfCsvText(frf).status().field(), "input_names[1]");
  frf.input_names = {"fx", "fy"};
  frf.output_names = {"x,1", "y"};
  EXPECT_EQ(FrfCsvText(frf).status().field(), "output_names[0]");
  frf.output_names = {"x", "y"};
  frf.freq_hz[1] = 1.0;
  EXPECT_EQ(FrfCsvText(frf).status().field(), "freq_hz[1]");  // validated first
}

// ---------------------------------------------------------------------------------------------
// Malformed files

TEST(FrfCsv, BadNumberNamesLineAndColumn) {
  std::string text = Csv2x3(20);
  // Line 17 holds row 15 (line 1 is the header); its column y1_u2_im is the 5th.
  std::istringstream lines(text);
  std::string line, rebuilt;
  for (int n = 1; std::getline(lines, line); ++n) {
    if (n == 17) {
      std::vector<std::string> fields;
      std::stringstream row(line);
      for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
      fields[4] = "abc";
      line.clear();
      for (std::size_t j = 0; j < fields.size(); ++j) line += (j ? "," : "") + fields[j];
    }
    rebuilt += line + "\n";
  }
  ExpectInvalid(ParseFrfCsv(rebuilt, "frf.csv").status(),
                "frf.csv:17: column 'y1_u2_im': 'abc' is not a number");
}

TEST(FrfCsv, RejectsMalformedNumbers) {
  const std::string header = "freq_hz,g_re,g_im\n";
  ExpectInvalid(ParseComplexCsv(header + "1,2,3\n2,1.5x,0\n", "f.csv").status(),
                "f.csv:3: column 'g_re': '1.5x' is not a number");
  ExpectInvalid(ParseComplexCsv(header + "1,2,\n", "f.csv").status(),
                "f.csv:2: column 'g_im': '' is not a number");
  ExpectInvalid(ParseComplexCsv(header + "1,nan,0\n", "f.csv").status(),
                "f.csv:2: column 'g_re': 'nan' is not finite");
  ExpectInvalid(ParseComplexCsv(header + "1,0,-inf\n", "f.csv").status(),
                "f.csv:2: column 'g_im': '-inf' is not finite");
  ExpectInvalid(ParseComplexCsv(header + "1,0,1e999\n", "f.csv").status(),
                "f.csv:2: column 'g_im': '1e999' is out of range");
}

TEST(FrfCsv, RejectsBadRowsAndGrid) {
  const std::string header = "freq_hz,g_re,g_im\n";
  ExpectInvalid(ParseComplexCsv(header + "1,2,3\n2,1\n", "f.csv").status(),
                "f.csv:3: 2 fields, expected 3");
  ExpectInvalid(ParseComplexCsv(header + "1,2,3,4\n", "f.csv").status(),
                "f.csv:2: 4 fields, expected 3");
  ExpectInvalid(ParseComplexCsv(header + "1,0,0\n2,0,0\n2,0,0\n", "f.csv").status(),
                "f.csv:4: column 'freq_hz': 2 is not greater than the previous 2");
  ExpectInvalid(ParseComplexCsv(header + "0,0,0\n", "f.csv").status(),
                "f.csv:2: column 'freq_hz': 0 is not positive");
  ExpectInvalid(ParseComplexCsv(header + "-5,0,0\n", "f.csv").status(),
                "f.csv:2: column 'freq_hz': -5 is not positive");
  ExpectInvalid(ParseComplexCsv(header, "f.csv").status(), "f.csv: no data rows");
  ExpectInvalid(ParseComplexCsv("", "f.csv").status(), "f.csv: empty file");
}

TEST(FrfCsv, RejectsBadHeaders) {
  ExpectInvalid(ParseComplexCsv("f,g_re,g_im\n1,0,0\n", "f.csv").status(),
                "f.csv:1: column 1 is 'f', expected 'freq_hz'");
  ExpectInvalid(ParseComplexCsv("freq_hz,g_re\n1,0\n", "f.csv").status(),
                "f.csv:1: column 'g_re' has no matching column 'g_im'");
  ExpectInvalid(ParseComplexCsv("freq_hz,g_im,h_re,h_im\n1,0,0,0\n", "f.csv").status(),
                "column 'g_im' has no matching column 'g_re'");
  ExpectInvalid(ParseComplexCsv("freq_hz,g_re,g_im,gain\n1,0,0,0\n", "f.csv").status(),
                "f.csv:1: column 4 'gain': expected a name <channel>_re or <channel>_im");
  ExpectInvalid(ParseComplexCsv("freq_hz,g_re,g_im,g_re\n1,0,0,0\n", "f.csv").status(),
                "column 4 'g_re' appears twice (also column 2)");
  ExpectInvalid(ParseComplexCsv("freq_hz\n1\n", "f.csv").status(), "no complex channels");
}

TEST(FrfCsv, RejectsAMissingMatrixEntry) {
  // y2_u2 missing: 3 channels cannot make the 2 x 2 their names span.
  const std::string text =
      "freq_hz,y1_u1_re,y1_u1_im,y1_u2_re,y1_u2_im,y2_u1_re,y2_u1_im\n1,0,0,0,0,0,0\n";
  ExpectInvalid(ParseFrfCsv(text, "p.csv").status(),
                "p.csv: entry (y2, u2) of the 2 x 2 matrix has no columns 'y2_u2_re', 'y2_u2_im'");
}

TEST(FrfCsv, ReportsAFileThatIsMissing) {
  const std::string path = std::string(SERVOTUNE_BINARY_DIR) + "/no/such.csv";
  ExpectInvalid(ReadFrfCsv(path).status(), "cannot open '" + path + "'");
}

// ---------------------------------------------------------------------------------------------
// Real files

TEST(FrfCsv, ReadsTheHddBenchmarkFile) {
  StatusOr<CsvChannels> channels = ReadComplexCsv(kHddCase1);
  ASSERT_TRUE(channels.ok()) << channels.status().ToString();
  EXPECT_EQ(channels->names, (std::vector<std::string>{"gp", "gv", "d"}));
  ASSERT_EQ(channels->freq_hz.size(), 25101);  // 1 Hz grid, 100 Hz .. 25.2 kHz (DESIGN.md §3.2)
  EXPECT_EQ(channels->freq_hz[0], 100.0);
  EXPECT_EQ(channels->freq_hz[25100], 25200.0);

  // The first data row, parsed here from the file's text with strtod.
  std::ifstream file(kHddCase1);
  std::string header, row;
  std::getline(file, header);
  std::getline(file, row);
  std::vector<double> expected;
  for (const char* p = row.c_str(); *p;) {
    char* end = nullptr;
    expected.push_back(std::strtod(p, &end));
    p = *end == ',' ? end + 1 : end;
  }
  ASSERT_EQ(expected.size(), 7u);
  EXPECT_EQ(channels->freq_hz[0], expected[0]);
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_EQ(channels->values[ch][0], Complex(expected[1 + 2 * ch], expected[2 + 2 * ch]))
        << channels->names[ch];
  ASSERT_NE(channels->Find("gv"), nullptr);
  EXPECT_EQ(channels->Find("nope"), nullptr);

  // Three channels without <out>_<in> names are not one matrix; each is a 1x1 FRF.
  ExpectInvalid(ReadFrfCsv(kHddCase1).status(), "channel 'gp'");
  StatusOr<Frf> gv = ChannelFrf(*channels, "gv", 1.0 / 50400.0);
  ASSERT_TRUE(gv.ok()) << gv.status().ToString();
  EXPECT_EQ(gv->name, "gv");
  EXPECT_EQ(gv->values(0, 0), Complex(expected[3], expected[4]));
  ExpectInvalid(ChannelFrf(*channels, "gx").status(), "no channel 'gx'");
}

TEST(FrfCsv, OneUnsplittableChannelIsA1x1Frf) {
  StatusOr<Frf> frf = ParseFrfCsv("freq_hz,gp_re,gp_im\n1,2,3\n", "gp.csv");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  EXPECT_EQ(frf->outputs, 1);
  EXPECT_EQ(frf->inputs, 1);
  EXPECT_EQ(frf->name, "gp");
  EXPECT_EQ(frf->values(0, 0), Complex(2.0, 3.0));

  // The last row need not end in a newline.
  frf = ParseFrfCsv("freq_hz,gp_re,gp_im\n1,2,3\n2,4,5", "gp.csv");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  ASSERT_EQ(frf->points(), 2);
  EXPECT_EQ(frf->values(1, 0), Complex(4.0, 5.0));
}

TEST(FrfCsv, ReadsAFileWrittenByNumpyAgainstTheModel) {
  // tests/data/frf/stage_2x2.csv: make_stage_2x2.py evaluates the 2x2 model below with numpy.
  StatusOr<Frf> frf =
      ReadFrfCsv(std::string(SERVOTUNE_SOURCE_DIR) + "/tests/data/frf/stage_2x2.csv");
  ASSERT_TRUE(frf.ok()) << frf.status().ToString();
  ASSERT_EQ(frf->points(), 50);
  EXPECT_EQ(frf->output_names, (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(frf->input_names, (std::vector<std::string>{"fx", "fy"}));
  const double w1 = 2 * EIGEN_PI * 30, w2 = 2 * EIGEN_PI * 80;
  for (int k = 0; k < frf->points(); ++k) {
    const double f = std::pow(10.0, 2.0 * k / 49.0);
    EXPECT_NEAR(frf->freq_hz[k], f, 1e-12 * f);
    const Complex s(0.0, 2 * EIGEN_PI * frf->freq_hz[k]);
    Eigen::Matrix2cd p;
    p << 1.0 / (s * s + 2 * 0.02 * w1 * s + w1 * w1), 0.3 / (s * s + 2 * 0.05 * w2 * s + w2 * w2),
        0.2 / (s * (s + 10.0)), 1.0 / (s * s);
    for (int o = 0; o < 2; ++o)
      for (int i = 0; i < 2; ++i)
        EXPECT_LT(std::abs(frf->at(k)(o, i) - p(o, i)), 1e-12 * std::abs(p(o, i))) << k;
  }
}

}  // namespace
}  // namespace servotune::frf
