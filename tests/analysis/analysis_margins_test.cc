// The analysis plugin's margins as MATLAB's allmargin lists them (issue 21), held against Octave's
// control package on issue 21's loop: a mass with a 420 Hz resonance under lead + PI + low-pass,
// conditionally stable. Octave's `margin` gives the upper gain margin and the phase margin; the
// polynomial roots that margin.m solves (Im L(jw) = 0, |L(jw)| = 1) give every crossing. Octave
// works on the transfer function, the plugin on FRF samples: on 40 000 log-spaced points from
// 1 Hz to 2 kHz (~12 000 a decade) linear interpolation in log f is good to ~2e-7 dB / deg here
// (h^2/8 times the curvature), so the test asks for 1e-6; the bundled example (2000 points) is
// held to 1e-4. Also: the delay margin in samples of a sampled loop against its closed form, and
// the `analyze` table with its upper and lower gain margin columns.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "analysis.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/text.h"

namespace servotune {
namespace {

using C = std::complex<double>;
constexpr double kPi = std::numbers::pi;

const std::string kExamples = std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/";
const std::string kCli = std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune";

// Issue 21's loop; clients/sim/make_example_mass_420hz.py writes the same one as the bundled
// example deploy/examples/mass_420hz_{plant,controller}.json.
struct MassLoop {
  double mass_kg = 1.0;
  double w_r = 2.0 * kPi * 420.0, zeta_r = 0.05;  // resonance
  double w_c = 2.0 * kPi * 50.0;                  // crossover
  double w_z = w_c / 3.0, w_p = 3.0 * w_c;        // lead
  double w_i = w_c / 8.0;                         // PI
  double w_l = 2.0 * kPi * 1000.0, zeta_l = 0.7;  // low-pass

  C Plant(C s) const {
    return 1.0 / (mass_kg * s * s) * w_r * w_r / (s * s + 2.0 * zeta_r * w_r * s + w_r * w_r);
  }
  C ControllerShape(C s) const {
    return (1.0 + s / w_z) / (1.0 + s / w_p) * (s + w_i) / s * w_l * w_l /
           (s * s + 2.0 * zeta_l * w_l * s + w_l * w_l);
  }
  // k with |P C k| = 1 at the crossover.
  double Gain() const { return 1.0 / std::abs(Plant(C(0, w_c)) * ControllerShape(C(0, w_c))); }

  // The same L = P C as an Octave tf, every number to 17 digits.
  std::string OctaveLoop() const {
    return Format(
        "s = tf('s');\n"
        "L = %.17g / (%.17g * s^2) * %.17g^2 / (s^2 + 2 * %.17g * %.17g * s + %.17g^2) * "
        "(1 + s / %.17g) / (1 + s / %.17g) * (s + %.17g) / s * %.17g^2 / "
        "(s^2 + 2 * %.17g * %.17g * s + %.17g^2);\n",
        Gain(), mass_kg, w_r, zeta_r, w_r, w_r, w_z, w_p, w_i, w_l, zeta_l, w_l, w_l);
  }

  v1::AnalysisRequest Request(const Eigen::ArrayXd& f_hz) const {
    frf::Frf p(f_hz, 1, 1), c(f_hz, 1, 1);
    for (Eigen::Index k = 0; k < f_hz.size(); ++k) {
      const C s(0.0, 2.0 * kPi * f_hz[k]);
      p.values(k, 0) = Plant(s);
      c.values(k, 0) = Gain() * ControllerShape(s);
    }
    v1::AnalysisRequest request;
    frf::ToProto(p, request.mutable_plant());
    frf::ToProto(c, request.mutable_controller());
    return request;
  }
};

Eigen::ArrayXd LogGrid(double f_lo, double f_hi, int points) {
  return Eigen::ArrayXd::LinSpaced(points, std::log10(f_lo), std::log10(f_hi))
      .unaryExpr([](double e) { return std::pow(10.0, e); });
}

struct Point {
  double hz = 0.0;
  double value = 0.0;  // dB at a phase crossover, deg at a gain crossover
};

// What Octave says about a loop: margin() and every crossing from margin.m's polynomials.
struct OctaveMargins {
  bool ok = false;
  double gm_db = 0.0, gm_hz = 0.0, pm_deg = 0.0, pm_hz = 0.0;
  std::vector<Point> phase_crossovers, gain_crossovers;
};

// Runs octave-cli (Debian octave + octave-control, deploy/install-deps.sh) on `loop` (Octave code
// that defines L) and reads its lines back.
OctaveMargins OctaveOf(const std::string& loop) {
  const std::string script =
      testing::TempDir() + "analysis_margins_" + std::to_string(::getpid()) + ".m";
  std::ofstream(script) << "pkg load control\n"
                        << loop << R"(
[gm, pm, wgm, wpm] = margin(L);
printf("margin %.17g %.17g %.17g %.17g\n", 20 * log10(gm), wgm / (2 * pi), pm, wpm / (2 * pi));
[num, den] = tfdata(L, "vector");
nj = num .* i.^(numel(num) - 1:-1:0);
dj = den .* i.^(numel(den) - 1:-1:0);
w = roots(imag(conv(nj, conj(dj))));
w = sort(real(w(abs(imag(w)) < sqrt(eps) & real(w) > 0)));
for x = w'
  v = polyval(num, i * x) / polyval(den, i * x);
  if real(v) < 0, printf("phase %.17g %.17g\n", x / (2 * pi), -20 * log10(abs(v))); end
end
p1 = conv(nj, conj(nj)); p2 = conv(dj, conj(dj)); n = max(numel(p1), numel(p2));
w = roots(real([zeros(1, n - numel(p1)) p1] - [zeros(1, n - numel(p2)) p2]));
w = sort(real(w(abs(imag(w)) < sqrt(eps) & real(w) > 0)));
for x = w'
  v = polyval(num, i * x) / polyval(den, i * x);
  printf("gain %.17g %.17g\n", x / (2 * pi), 180 + arg(v) * 180 / pi);
end
)";
  OctaveMargins out;
  // Octave 7 prints a harmless "ignoring const execution_exception" on exit: stderr is dropped.
  std::FILE* pipe =
      ::popen(("octave-cli -q --no-init-file " + script + " 2>/dev/null").c_str(), "r");
  if (pipe == nullptr) return out;
  char line[512];
  bool have_margin = false;
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    Point p;
    if (kind == "margin") {
      have_margin = static_cast<bool>(in >> out.gm_db >> out.gm_hz >> out.pm_deg >> out.pm_hz);
    } else if (kind == "phase" && in >> p.hz >> p.value) {
      out.phase_crossovers.push_back(p);
    } else if (kind == "gain" && in >> p.hz >> p.value) {
      out.gain_crossovers.push_back(p);
    }
  }
  const int rc = ::pclose(pipe);
  out.ok = have_margin && WIFEXITED(rc) && WEXITSTATUS(rc) == 0;
  std::remove(script.c_str());
  return out;
}

// Octave's crossings inside [f_lo, f_hi] (its roots cover all frequencies, the FRF only its grid).
std::vector<Point> Within(const std::vector<Point>& points, double f_lo, double f_hi) {
  std::vector<Point> in;
  for (const Point& p : points)
    if (p.hz >= f_lo && p.hz <= f_hi) in.push_back(p);
  return in;
}

// Every crossing and margin of `m` against Octave, to `tol` in dB / deg and tol relative in Hz.
void ExpectAgreesWithOctave(const v1::AllMargins& m, const OctaveMargins& octave, double f_lo,
                            double f_hi, double tol) {
  // margin(): the upper gain margin and the phase margin.
  EXPECT_NEAR(m.upper_gain_margin_db(), octave.gm_db, tol);
  EXPECT_NEAR(m.upper_phase_crossover_hz(), octave.gm_hz, tol * octave.gm_hz);
  EXPECT_NEAR(m.phase_margin_deg(), octave.pm_deg, tol);
  EXPECT_NEAR(m.phase_margin_hz(), octave.pm_hz, tol * octave.pm_hz);
  // Every crossing.
  const std::vector<Point> phase = Within(octave.phase_crossovers, f_lo, f_hi);
  ASSERT_EQ(m.phase_crossovers_hz_size(), static_cast<int>(phase.size()));
  for (size_t i = 0; i < phase.size(); ++i) {
    EXPECT_NEAR(m.phase_crossovers_hz(static_cast<int>(i)), phase[i].hz, tol * phase[i].hz);
    EXPECT_NEAR(m.gain_margins_db(static_cast<int>(i)), phase[i].value, tol);
  }
  const std::vector<Point> gain = Within(octave.gain_crossovers, f_lo, f_hi);
  ASSERT_EQ(m.gain_crossovers_hz_size(), static_cast<int>(gain.size()));
  for (size_t i = 0; i < gain.size(); ++i) {
    EXPECT_NEAR(m.gain_crossovers_hz(static_cast<int>(i)), gain[i].hz, tol * gain[i].hz);
    EXPECT_NEAR(m.phase_margins_deg(static_cast<int>(i)), gain[i].value, tol);
    // The delay margin from Octave's crossing by its definition, PM [rad] / w_c = PM / (360 f_c),
    // to the PM's tolerance over 360 f_c plus the crossover's relative one.
    const double dm_s = gain[i].value / (360.0 * gain[i].hz);
    EXPECT_NEAR(m.delay_margins_s(static_cast<int>(i)), dm_s,
                tol / (360.0 * gain[i].hz) + tol * dm_s);
  }
  // The loop is conditionally stable: the lower margin is the crossing with |L| > 1.
  ASSERT_EQ(phase.size(), 2u);
  EXPECT_LT(phase[0].value, 0.0);
  EXPECT_NEAR(m.lower_gain_margin_db(), -phase[0].value, tol);
  EXPECT_NEAR(m.lower_phase_crossover_hz(), phase[0].hz, tol * phase[0].hz);
  EXPECT_TRUE(m.conditionally_stable());
  EXPECT_EQ(m.sample_time_s(), 0.0);  // continuous data: delays in seconds only
  EXPECT_EQ(m.delay_margins_samples_size(), 0);
}

TEST(AnalysisMargins, IssueLoopAgreesWithOctaveToOneMillionth) {
  const MassLoop loop;
  const OctaveMargins octave = OctaveOf(loop.OctaveLoop());
  ASSERT_TRUE(octave.ok) << "octave-cli with the control package is needed "
                            "(deploy/install-deps.sh installs octave and octave-control)";
  const double f_lo = 1.0, f_hi = 2000.0;
  v1::AnalysisResult result;
  ASSERT_TRUE(analysis::Analyze(loop.Request(LogGrid(f_lo, f_hi, 40000)), &result).ok());
  ASSERT_EQ(result.loops_size(), 1);
  ExpectAgreesWithOctave(result.loops(0).all_margins(), octave, f_lo, f_hi, 1e-6);
  // A 1 x 1 loop is its own characteristic locus.
  ASSERT_EQ(result.loci().locus_margins_size(), 1);
  ExpectAgreesWithOctave(result.loci().locus_margins(0), octave, f_lo, f_hi, 1e-6);
  // The old single gain margin is the crossing nearest 0 dB, here the upper one.
  EXPECT_NEAR(result.loops(0).margins().gain_margin_db(), octave.gm_db, 1e-6);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(AnalysisMargins, BundledExampleIsTheIssueLoopAndTheTableShowsBothGainMargins) {
  // The bundled FRFs are the issue's loop.
  const MassLoop loop;
  v1::FrequencyResponse plant, controller;
  ASSERT_TRUE(ReadJsonFile(kExamples + "mass_420hz_plant.json", &plant).ok());
  ASSERT_TRUE(ReadJsonFile(kExamples + "mass_420hz_controller.json", &controller).ok());
  ASSERT_EQ(plant.freq_hz_size(), 2000);
  for (int k = 0; k < plant.freq_hz_size(); k += 199) {
    const C s(0.0, 2.0 * kPi * plant.freq_hz(k));
    EXPECT_NEAR(std::abs(C(plant.re(k), plant.im(k)) / loop.Plant(s) - 1.0), 0.0, 1e-12);
    EXPECT_NEAR(
        std::abs(C(controller.re(k), controller.im(k)) / (loop.Gain() * loop.ControllerShape(s)) -
                 1.0),
        0.0, 1e-12);
  }

  const OctaveMargins octave = OctaveOf(loop.OctaveLoop());
  ASSERT_TRUE(octave.ok) << "octave-cli with the control package is needed";
  const std::string out = testing::TempDir() + "analysis_margins_" + std::to_string(::getpid());
  const std::string command = kCli + " analyze --plant " + kExamples +
                              "mass_420hz_plant.json --controller " + kExamples +
                              "mass_420hz_controller.json --out " + out + ".json > " + out + ".txt";
  const int rc = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 0) << command;
  v1::AnalysisResult result;
  ASSERT_TRUE(ParseJson(Slurp(out + ".json"), &result).ok());
  ASSERT_EQ(result.loops_size(), 1);
  ExpectAgreesWithOctave(result.loops(0).all_margins(), octave, 1.0, 2000.0, 1e-4);

  // The table: upper and lower gain margin in two columns, with the values Octave finds, and the
  // conditional stability in words.
  const std::string table = Slurp(out + ".txt");
  EXPECT_NE(table.find("upper GM[dB] @ Hz  lower GM[dB] @ Hz"), std::string::npos) << table;
  const double lower_db = -octave.phase_crossovers.at(0).value;
  const std::string row = Format("%+.2f @ %7.2f   %+.2f @ %7.2f", octave.gm_db, octave.gm_hz,
                                 -lower_db, octave.phase_crossovers.at(0).hz);
  EXPECT_NE(table.find(row), std::string::npos) << "no '" << row << "' in\n" << table;
  EXPECT_NE(table.find(Format("PM +%.2f deg", octave.pm_deg)), std::string::npos) << table;
  EXPECT_NE(table.find(Format("conditionally stable: a gain reduction by %.2f dB", lower_db)),
            std::string::npos)
      << table;
  std::remove((out + ".json").c_str());
  std::remove((out + ".txt").c_str());
}

TEST(AnalysisMargins, SampledLoopGivesTheDelayMarginInSamples) {
  // L(z) = K T z^-1 / (z - 1), z = e^{j theta}, theta = w T: z - 1 = 2 j sin(theta/2) e^{j
  // theta/2}, so |L| = K T / (2 sin(theta/2)) and arg L = -90 deg - 3 theta / 2. Gain crossover:
  // theta_c = 2 asin(K T / 2), PM = 90 deg - 3 theta_c / 2, delay margin PM [rad] / theta_c
  // samples. Phase crossover at theta = pi/3 with |L| = K T: GM = -20 log10(K T).
  const double sample_time_s = 1e-3, gain = 200.0, kt = gain * sample_time_s;
  const Eigen::ArrayXd f = LogGrid(0.5, 0.499 / sample_time_s, 20000);
  frf::Frf p(f, 1, 1), c(f, 1, 1);
  p.sample_time_s = c.sample_time_s = sample_time_s;
  for (Eigen::Index k = 0; k < f.size(); ++k) {
    const C z = std::exp(C(0.0, 2.0 * kPi * f[k] * sample_time_s));
    p.values(k, 0) = sample_time_s / (z * (z - 1.0));
    c.values(k, 0) = gain;
  }
  v1::AnalysisRequest request;
  frf::ToProto(p, request.mutable_plant());
  frf::ToProto(c, request.mutable_controller());
  v1::AnalysisResult result;
  ASSERT_TRUE(analysis::Analyze(request, &result).ok());
  const v1::AllMargins& m = result.loops(0).all_margins();

  const double theta_c = 2.0 * std::asin(kt / 2.0);
  const double pm_deg = 90.0 - 1.5 * theta_c * 180.0 / kPi;
  const double dm_samples = pm_deg * kPi / 180.0 / theta_c;
  EXPECT_EQ(m.sample_time_s(), sample_time_s);
  ASSERT_EQ(m.gain_crossovers_hz_size(), 1);
  EXPECT_NEAR(m.gain_crossovers_hz(0), theta_c / (2.0 * kPi * sample_time_s), 1e-5);
  EXPECT_NEAR(m.phase_margins_deg(0), pm_deg, 1e-5);
  ASSERT_EQ(m.delay_margins_samples_size(), 1);
  EXPECT_NEAR(m.delay_margins_samples(0), dm_samples, 1e-6);
  EXPECT_NEAR(m.delay_margin_samples(), dm_samples, 1e-6);
  EXPECT_NEAR(m.delay_margin_s(), dm_samples * sample_time_s, 1e-9);
  ASSERT_EQ(m.phase_crossovers_hz_size(), 1);
  EXPECT_NEAR(m.upper_phase_crossover_hz(), 1.0 / (6.0 * sample_time_s), 1e-4);
  EXPECT_NEAR(m.upper_gain_margin_db(), -20.0 * std::log10(kt), 1e-5);
  EXPECT_FALSE(m.conditionally_stable());
  // The table gives the delay margin in both units.
  EXPECT_NE(result.outcome().report().find(Format("%.4g ms", 1e3 * dm_samples * sample_time_s)),
            std::string::npos)
      << result.outcome().report();
  EXPECT_NE(result.outcome().report().find(Format("(%.2f samples)", dm_samples)), std::string::npos)
      << result.outcome().report();
}

}  // namespace
}  // namespace servotune
