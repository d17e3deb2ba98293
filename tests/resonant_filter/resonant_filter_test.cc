// The resonant_filter plugin on the dual-stage HDD benchmark (shared/data/hdd_benchmark):
// the given loops against the benchmark's reference figures (an independent numpy
// re-implementation), the identified frequencies against the reference peaks, the full 9-case,
// 25 101-point design checked against (6.14) by an independent recomputation of L from the
// returned filter terms, native against Ipopt on a thinned grid, the CLI, and bad input.
#include "resonant_filter.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "hdd_benchmark.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/lti/biquad.h"

namespace servotune::resonant_filter {
namespace {

using Complex = std::complex<double>;
using Eigen::ArrayXcd;
using Eigen::ArrayXd;

std::string DataDir() {
  const char* env = std::getenv("SERVOTUNE_HDD_DATA");
  return env ? env : "/work/shared/data/hdd_benchmark";
}
bool HaveData() { return std::filesystem::exists(DataDir() + "/frf_case1.csv"); }

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// reference_figures.json as a Struct.
const google::protobuf::Struct& ReferenceFigures() {
  static const google::protobuf::Struct figures = [] {
    google::protobuf::Struct s;
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(
                    Slurp(DataDir() + "/reference_figures.json"), &s)
                    .ok());
    return s;
  }();
  return figures;
}
// The reference's 8 largest peaks of the nominal case's |S d| (>= 100 Hz apart), in its order.
std::vector<double> ReferencePeaksHz() {
  const auto& list = ReferenceFigures()
                         .fields()
                         .at("case2_candidate_peaks")
                         .struct_value()
                         .fields()
                         .at("abs_Sd_local_maxima_>=100Hz_apart_largest8_hz")
                         .list_value();
  std::vector<double> hz;
  for (const auto& v : list.values()) hz.push_back(v.number_value());
  return hz;
}
double CaseFigure(int case_number, const std::string& key) {
  const auto& cases = ReferenceFigures().fields().at("cases").struct_value().fields();
  return cases.at(std::to_string(case_number)).struct_value().fields().at(key).number_value();
}

// One case's data, read here from the request (not from the plugin's internals).
struct CaseData {
  ArrayXcd gp, gv, d;
};
CaseData Case(const v1::ResonantFilterRequest& request, int c) {
  const int K = request.freq_hz_size();
  auto read = [K](const v1::FrequencyResponse& p) {
    ArrayXcd v(K);
    for (int k = 0; k < K; ++k) v[k] = Complex(p.re(k), p.im(k));
    return v;
  };
  const auto& rc = request.cases(c);
  return {read(rc.g_pzt()), read(rc.g_vcm()), read(rc.disturbance())};
}

// F(z) of the returned terms, evaluated independently of the SDK: each term Tustin pre-warped at
// its w_i, i.e. the continuous term at Omega = w_i tan(pi f T_s) / tan(w_i T_s / 2).
ArrayXcd FilterFromTerms(const v1::ResonantActuatorFilter& filter, const ArrayXd& f, double ts) {
  ArrayXcd response = ArrayXcd::Ones(f.size());
  for (const auto& t : filter.terms()) {
    const double w = 2 * std::numbers::pi * t.frequency_hz();
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      const double omega = w * std::tan(std::numbers::pi * f[k] * ts) / std::tan(w * ts / 2);
      const Complex s(0, omega);
      response[k] += (t.rho1() * 2 * t.zeta() * w * s + t.rho2() * w * w) /
                     (s * s + 2 * t.zeta() * w * s + w * w);
    }
  }
  return response;
}

// An actuator's filter with the terms of `reference` (frequencies, zeta) and the weights `rho`
// (rho1, rho2 per term, as in the CCP log).
v1::ResonantActuatorFilter WithRho(const v1::ResonantActuatorFilter& reference,
                                   const google::protobuf::RepeatedField<double>& rho) {
  v1::ResonantActuatorFilter filter = reference;
  EXPECT_EQ(rho.size(), 2 * filter.terms_size());
  for (int i = 0; i < filter.terms_size() && 2 * i + 1 < rho.size(); ++i) {
    filter.mutable_terms(i)->set_rho1(rho[2 * i]);
    filter.mutable_terms(i)->set_rho2(rho[2 * i + 1]);
  }
  return filter;
}

// (6.14) of filters F_p, F_v over every case of a request, recomputed from the data.
struct Constraints {
  double worst_error = 0;  // max_c,k |d / (1 + L)|                        (6.14b)
  double stroke = 0;       // max_c,k |G_p F_p d / (1 + L)| / y_p,max      (6.14c), <= 1
  double margin = 1e300;   // min_c min_k |1 + L| / r_c                    (6.14d), >= 1
  double cos_phase = 1;    // min_c,k cos angle((1 + L) / (1 + G))         (6.4d), >= 0
};
Constraints Evaluate614(const v1::ResonantFilterRequest& request, const ArrayXcd& fp,
                        const ArrayXcd& fv) {
  double y_max = 0;  // (6.13)
  for (int c = 0; c < request.cases_size(); ++c) {
    const CaseData d = Case(request, c);
    y_max = std::max(y_max, (d.gp * d.d / (1.0 + d.gp + d.gv)).abs().maxCoeff());
  }
  Constraints out;
  for (int c = 0; c < request.cases_size(); ++c) {
    const CaseData d = Case(request, c);
    const ArrayXcd one_plus_g = 1.0 + d.gp + d.gv;
    const ArrayXcd one_plus_l = 1.0 + d.gp * fp + d.gv * fv;
    const double bound = std::min(std::pow(10.0, -6.0 / 20), one_plus_g.abs().minCoeff());
    out.worst_error = std::max(out.worst_error, (d.d / one_plus_l).abs().maxCoeff());
    out.stroke =
        std::max(out.stroke, ((d.gp * fp * d.d).abs() / one_plus_l.abs()).maxCoeff() / y_max);
    out.margin = std::min(out.margin, one_plus_l.abs().minCoeff() / bound);
    out.cos_phase = std::min(
        out.cos_phase, (one_plus_g.conjugate() * one_plus_l / (one_plus_g.abs() * one_plus_l.abs()))
                           .real()
                           .minCoeff());
  }
  return out;
}

// The RMS of e on the benchmark's own grid, each point one 1 Hz DFT bin of the one-sided amplitude
// spectrum: |e_k|^2 / 2 per bin below Nyquist, |e_K|^2 in the Nyquist bin (its amplitude is the
// (1/N)-scaled DFT, README of the data).
double RmsOnBinGrid(const ArrayXd& amplitude) {
  const Eigen::Index K = amplitude.size();
  return std::sqrt(amplitude.head(K - 1).square().sum() / 2 + amplitude[K - 1] * amplitude[K - 1]);
}

// The full benchmark design, once for the suite.
class HddDesign : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!HaveData()) return;
    auto loaded = LoadHddBenchmark(DataDir());
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    request_ = new v1::ResonantFilterRequest(*loaded);
    result_ = new v1::ResonantFilterResult;
    Status s = Design(*request_, result_);
    ASSERT_TRUE(s.ok()) << s.ToString();
    std::printf("%s\n", result_->outcome().report().c_str());
  }
  static void TearDownTestSuite() {
    delete request_;
    delete result_;
  }
  void SetUp() override {
    if (!HaveData()) GTEST_SKIP() << "no benchmark data in " << DataDir();
  }
  static const v1::ResonantFilterRequest& request() { return *request_; }
  static const v1::ResonantFilterResult& result() { return *result_; }
  static ArrayXd Grid() {
    return Eigen::Map<const ArrayXd>(request_->freq_hz().data(), request_->freq_hz_size());
  }

  static v1::ResonantFilterRequest* request_;
  static v1::ResonantFilterResult* result_;
};
v1::ResonantFilterRequest* HddDesign::request_ = nullptr;
v1::ResonantFilterResult* HddDesign::result_ = nullptr;

TEST_F(HddDesign, GivenLoopsMatchTheReferenceFigures) {
  ASSERT_EQ(result().cases_size(), 9);
  for (int c = 0; c < 9; ++c) {
    const auto& r = result().cases(c);
    EXPECT_NEAR(r.modulus_margin_before(), CaseFigure(c + 1, "min_abs_1_plus_G"), 1e-5) << c;
    EXPECT_NEAR(r.rms_error_before_m(), CaseFigure(c + 1, "e_rms_m_from_|S d|_100_25200hz"),
                1e-4 * r.rms_error_before_m())
        << c;
    EXPECT_NEAR(r.stroke_before_m(), CaseFigure(c + 1, "yp_max_m_(max_f|Gp d/(1+G)|)"),
                1e-5 * r.stroke_before_m())
        << c;
  }
  // (6.13): y_p,max is the largest given stroke over the cases (cases 4-6).
  EXPECT_NEAR(result().stroke_limit_m(),
              ReferenceFigures().fields().at("yp_max_over_all_cases_m").number_value(), 1e-14);
}

TEST_F(HddDesign, IdentifiedFrequenciesAreTheLargestPeaksOfTheDisturbanceThroughS) {
  ASSERT_TRUE(result().frequencies_identified());
  ASSERT_EQ(result().filter_frequencies_hz_size(), 8);
  // The reference's 8 largest peaks of the nominal case's |S d| (>= 100 Hz apart); over the 9
  // cases (the worst case's |S d| per frequency) the same disturbance lines come out.
  std::vector<double> expected = ReferencePeaksHz(), found(result().filter_frequencies_hz().begin(),
                                                           result().filter_frequencies_hz().end());
  std::sort(expected.begin(), expected.end());
  std::sort(found.begin(), found.end());
  ASSERT_EQ(found.size(), expected.size());
  for (size_t i = 0; i < found.size(); ++i) EXPECT_NEAR(found[i], expected[i], 2.0) << i;
  // Each is a local maximum of max_c |S_c d_c| recomputed here.
  const ArrayXd f = Grid();
  ArrayXd worst = ArrayXd::Zero(f.size());
  for (int c = 0; c < 9; ++c) {
    const CaseData data = Case(request(), c);
    worst = worst.max((data.d / (1.0 + data.gp + data.gv)).abs());
  }
  for (double hz : found) {
    const int k = static_cast<int>(std::lround(hz - f[0]));
    ASSERT_EQ(f[k], hz);
    EXPECT_GT(worst[k], worst[k - 1]) << hz;
    EXPECT_GE(worst[k], worst[k + 1]) << hz;
  }
}

TEST(ResonantFilter, NominalCasePeaksAreTheReferencePeaksInOrder) {
  if (!HaveData()) GTEST_SKIP();
  HddBenchmarkOptions options;
  options.cases = {2};
  auto request = LoadHddBenchmark(DataDir(), options);
  ASSERT_TRUE(request.ok());
  request->set_max_iterations(1);
  request->set_omit_spectra(true);
  v1::ResonantFilterResult result;
  ASSERT_TRUE(Design(*request, &result).ok());
  const std::vector<double> reference = ReferencePeaksHz();
  ASSERT_EQ(result.filter_frequencies_hz_size(), static_cast<int>(reference.size()));
  for (size_t i = 0; i < reference.size(); ++i) {
    EXPECT_EQ(result.filter_frequencies_hz(static_cast<int>(i)), reference[i]) << i;
  }
}

// (6.14) at every grid point of every case, with L recomputed from the returned terms.
TEST_F(HddDesign, EveryConstraintHoldsAtEveryGridPoint) {
  ASSERT_TRUE(result().outcome().feasible()) << result().outcome().explanation();
  const ArrayXd f = Grid();
  const double ts = request().sample_time_s();
  ASSERT_EQ(result().filters_size(), 2);
  const ArrayXcd fp = FilterFromTerms(result().filters(0), f, ts);
  const ArrayXcd fv = FilterFromTerms(result().filters(1), f, ts);
  // The returned biquad cascades and FRFs are the same filters, as implemented.
  for (int a = 0; a < 2; ++a) {
    auto cascade = lti::FromProto(result().filters(a).filter().discrete());
    ASSERT_TRUE(cascade.ok());
    EXPECT_TRUE(cascade->Stable());
    const ArrayXcd from_terms = a == 0 ? fp : fv;
    EXPECT_LT((cascade->Evaluate(f) - from_terms).abs().maxCoeff(), 1e-8) << a;
    const auto& frf = result().filters(a).filter().frf();
    ASSERT_EQ(frf.re_size(), f.size());
    for (int k = 0; k < f.size(); k += 97) {
      EXPECT_NEAR(frf.re(k), from_terms[k].real(), 1e-8);
      EXPECT_NEAR(frf.im(k), from_terms[k].imag(), 1e-8);
    }
  }
  // y_p,max (6.13) and the margin bound from the given loops.
  double y_max = 0;
  for (int c = 0; c < 9; ++c) {
    const CaseData d = Case(request(), c);
    y_max = std::max(y_max, (d.gp * d.d / (1.0 + d.gp + d.gv)).abs().maxCoeff());
  }
  const double relative = 1e-8;  // what an interior-point solution meets its bounds to
  for (int c = 0; c < 9; ++c) {
    const CaseData d = Case(request(), c);
    const ArrayXcd one_plus_g = 1.0 + d.gp + d.gv;
    const ArrayXcd one_plus_l = 1.0 + d.gp * fp + d.gv * fv;
    const double bound = std::min(std::pow(10.0, -6.0 / 20), one_plus_g.abs().minCoeff());
    // (6.14c) stroke, (6.14d) modulus margin, (6.4d) phase within +-90 deg of 1 + G.
    EXPECT_LE(((d.gp * fp * d.d).abs() / one_plus_l.abs()).maxCoeff(), y_max * (1 + relative)) << c;
    EXPECT_GE(one_plus_l.abs().minCoeff(), bound * (1 - relative)) << c;
    EXPECT_GE((one_plus_g.conjugate() * one_plus_l / (one_plus_g.abs() * one_plus_l.abs()))
                  .real()
                  .minCoeff(),
              -relative)
        << c;
    // The reported figures are these.
    const auto& r = result().cases(c);
    EXPECT_NEAR(r.modulus_margin_after(), one_plus_l.abs().minCoeff(), 1e-9);
    EXPECT_NEAR(r.worst_error_after_m(), (d.d / one_plus_l).abs().maxCoeff(), 1e-9 * 1e-9);
    EXPECT_NEAR(r.stroke_after_m(), ((d.gp * fp * d.d) / one_plus_l).abs().maxCoeff(), 1e-18);
    EXPECT_LE(r.max_phase_deviation_deg(), 90.0 + 1e-6);
    ASSERT_EQ(f[f.size() - 1], 0.5 / ts);  // the grid ends in the Nyquist bin
    const double rms = RmsOnBinGrid((d.d / one_plus_l).abs());
    EXPECT_NEAR(r.rms_error_after_m(), rms, 1e-9 * rms);
    const double rms_before = RmsOnBinGrid((d.d / one_plus_g).abs());
    EXPECT_NEAR(r.rms_error_before_m(), rms_before, 1e-9 * rms_before);
  }
}

TEST_F(HddDesign, WorstErrorFallsAndTheRmsFallsInEveryCase) {
  EXPECT_LT(result().worst_error_after_m(), result().worst_error_before_m());
  double worst_after = 0;
  for (const auto& r : result().cases()) {
    EXPECT_LT(r.rms_error_after_m(), r.rms_error_before_m()) << r.name();
    EXPECT_LE(r.stroke_after_m(), r.stroke_limit_m() * (1 + 1e-8)) << r.name();
    worst_after = std::max(worst_after, r.worst_error_after_m());
  }
  EXPECT_DOUBLE_EQ(worst_after, result().worst_error_after_m());
}

TEST_F(HddDesign, CcpConvergesMonotonically) {
  EXPECT_EQ(result().outcome().solver().termination(), "converged")
      << result().outcome().solver().full_report();
  double previous = result().worst_error_before_m();
  int accepted = 0;
  for (const auto& it : result().ccp_log()) {
    if (!it.accepted()) continue;
    ++accepted;
    EXPECT_LE(it.worst_error_m(), previous * (1 + 1e-12)) << it.iteration();
    EXPECT_EQ(it.violation(), 0.0);
    EXPECT_GT(it.working_set_size(), 0);
    EXPECT_LT(it.working_set_size(), result().grid_points());  // screened
    previous = it.worst_error_m();
  }
  EXPECT_GE(accepted, 2);
  EXPECT_NEAR(previous, result().worst_error_after_m(), 1e-12 * previous);
}

// Every accepted iterate, rebuilt here from the terms the log exports and checked against (6.14)
// on the full grid (not the plugin's own judgement): feasible, and the worst error non-increasing.
TEST_F(HddDesign, EveryAcceptedIterateIsFeasibleAndTheWorstErrorNeverRises) {
  const ArrayXd f = Grid();
  const double ts = request().sample_time_s();
  double previous = result().worst_error_before_m();
  int accepted = 0;
  const v1::ResonantCcpIteration* last = nullptr;
  for (const auto& it : result().ccp_log()) {
    if (!it.accepted()) continue;
    ++accepted;
    last = &it;
    const ArrayXcd fp = FilterFromTerms(WithRho(result().filters(0), it.rho_pzt()), f, ts);
    const ArrayXcd fv = FilterFromTerms(WithRho(result().filters(1), it.rho_vcm()), f, ts);
    const Constraints k = Evaluate614(request(), fp, fv);
    EXPECT_LE(k.worst_error, previous * (1 + 1e-12)) << "iteration " << it.iteration();
    EXPECT_NEAR(k.worst_error, it.worst_error_m(), 1e-9 * k.worst_error) << it.iteration();
    EXPECT_LE(k.stroke, 1 + 1e-8) << it.iteration();
    EXPECT_GE(k.margin, 1 - 1e-8) << it.iteration();
    EXPECT_GE(k.cos_phase, -1e-8) << it.iteration();
    std::printf(
        "iteration %d: worst |e| %.6f nm (recomputed), stroke/y_max %.6f, "
        "min |1+L|/r_c %.6f\n",
        it.iteration(), k.worst_error * 1e9, k.stroke, k.margin);
    previous = k.worst_error;
  }
  ASSERT_GE(accepted, 2);
  // The last accepted iterate is the returned design.
  for (int i = 0; i < result().filters(0).terms_size(); ++i) {
    EXPECT_EQ(last->rho_pzt(2 * i), result().filters(0).terms(i).rho1());
    EXPECT_EQ(last->rho_pzt(2 * i + 1), result().filters(0).terms(i).rho2());
    EXPECT_EQ(last->rho_vcm(2 * i), result().filters(1).terms(i).rho1());
    EXPECT_EQ(last->rho_vcm(2 * i + 1), result().filters(1).terms(i).rho2());
  }
}

// The RMS of e from the amplitude spectrum on a thinned grid (spectrum_bin_hz 1 Hz: each point
// stands for `stride` bins) against the same filters on the full 1 Hz grid, computed here, and the
// given loop's full-grid RMS against the reference figures. d is a line-rich spectrum (RRO lines at
// multiples of 120 Hz, fan resonances a few Hz wide), so the thinned sum estimates the band's
// power only on a grid that resolves it and is not commensurate with the RRO lines: stride 7
// (coprime with 120: every 7th harmonic on the grid, weighted 7) agrees to < 1 % for the given
// loop; stride 20 holds every harmonic, each counted 20 times (+44 %, printed, not asserted).
TEST(ResonantFilter, RmsOnAThinnedGridIsTheFullGridRms) {
  if (!HaveData()) GTEST_SKIP();
  HddBenchmarkOptions options;
  options.cases = {2, 4, 9};
  auto full = LoadHddBenchmark(DataDir(), options);
  ASSERT_TRUE(full.ok());
  const ArrayXd f = Eigen::Map<const ArrayXd>(full->freq_hz().data(), full->freq_hz_size());
  for (const int stride : {7, 20}) {
    options.stride = stride;
    auto thinned = LoadHddBenchmark(DataDir(), options);
    ASSERT_TRUE(thinned.ok());
    EXPECT_EQ(thinned->spectrum_bin_hz(), 1.0);
    thinned->set_omit_spectra(true);
    v1::ResonantFilterResult result;
    ASSERT_TRUE(Design(*thinned, &result).ok());
    ASSERT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
    const ArrayXcd fp = FilterFromTerms(result.filters(0), f, full->sample_time_s());
    const ArrayXcd fv = FilterFromTerms(result.filters(1), f, full->sample_time_s());
    for (int c = 0; c < 3; ++c) {
      const CaseData d = Case(*full, c);
      const double before = RmsOnBinGrid((d.d / (1.0 + d.gp + d.gv)).abs());
      const double after = RmsOnBinGrid((d.d / (1.0 + d.gp * fp + d.gv * fv)).abs());
      const auto& r = result.cases(c);
      std::printf(
          "stride %2d, %s: RMS e before %.4f nm (full grid %.4f, %+.1f %%), after %.4f nm "
          "(these filters on the full grid %.4f, %+.1f %%)\n",
          stride, r.name().c_str(), r.rms_error_before_m() * 1e9, before * 1e9,
          100 * (r.rms_error_before_m() / before - 1), r.rms_error_after_m() * 1e9, after * 1e9,
          100 * (r.rms_error_after_m() / after - 1));
      EXPECT_NEAR(before, CaseFigure(options.cases[c], "e_rms_m_from_|S d|_100_25200hz"),
                  1e-4 * before);
      if (stride == 7) {
        EXPECT_NEAR(r.rms_error_before_m(), before, 0.02 * before) << r.name();
        // A few % lower: the design sees only the thinned points, so it suppresses the
        // resonance lines there more than between them (measured -3 %).
        EXPECT_NEAR(r.rms_error_after_m(), after, 0.05 * after) << r.name();
        EXPECT_LT(r.rms_error_after_m(), after) << r.name();
      }
    }
    if (stride == 7) {
      // One bin per point (spectrum_bin_hz 0): the plain sum over 1/7 of the bins.
      thinned->set_spectrum_bin_hz(0);
      thinned->set_max_iterations(1);
      v1::ResonantFilterResult per_point;
      ASSERT_TRUE(Design(*thinned, &per_point).ok());
      EXPECT_NEAR(per_point.cases(0).rms_error_before_m() / result.cases(0).rms_error_before_m(),
                  1 / std::sqrt(7.0), 1e-3 / std::sqrt(7.0));
    }
  }
}

// Ipopt costs ~30 ms of CPU an iteration on these subproblems (the native method ~3 ms), so the
// comparison runs on a thinned grid, one case (4: the one with the smallest given margin) and
// three filters; the full design with Ipopt is in resonant_filter_bench.
TEST(ResonantFilter, NativeAndIpoptGiveTheSameDesignOnAThinnedGrid) {
  // Measured: worst error 6e-10 relative, rho 9e-6, the FRFs 1.1e-5 relative. rho is determined
  // only to ~1e-5: the designs sit on a near-flat direction of the problem. The two CCP runs agree
  // to 1e-9 in rho for the first two iterations (trust region active); from the third on their
  // iterates differ by 1e-6 - 1e-5 in rho while their worst errors differ by < 3e-8 relative (an
  // interior-point solve to gap 1e-8 fixes the point along such a direction only that well; 7
  // grid points are active to 1e-7 at the final design, for 13 variables). The FRF difference is
  // that same direction, so it is compared relative to |F| at every grid point.
  const double kObjectiveAgreement = 1e-7, kRhoAgreement = 5e-5, kFrfAgreement = 5e-5;
  if (!HaveData()) GTEST_SKIP();
  HddBenchmarkOptions options;
  options.cases = {4};
  options.stride = 20;  // 1 256 points
  auto request = LoadHddBenchmark(DataDir(), options);
  ASSERT_TRUE(request.ok());
  request->set_omit_spectra(true);
  for (double f : {6660.0, 3300.0, 2200.0}) request->add_frequencies_hz(f);
  v1::ResonantFilterResult native, ipopt;
  ASSERT_TRUE(Design(*request, &native).ok());
  request->set_backend(v1::CONIC_BACKEND_IPOPT);
  ASSERT_TRUE(Design(*request, &ipopt).ok());
  std::printf("native: %s\nipopt:  %s\n",
              native.outcome().solver().full_report().substr(0, 120).c_str(),
              ipopt.outcome().solver().full_report().substr(0, 120).c_str());
  ASSERT_TRUE(native.outcome().feasible() && ipopt.outcome().feasible())
      << ipopt.outcome().explanation();
  EXPECT_EQ(native.outcome().solver().termination(), "converged");
  EXPECT_EQ(ipopt.outcome().solver().termination(), "converged");
  EXPECT_LT(native.worst_error_after_m(), 0.8 * native.worst_error_before_m());
  // The designs: the worst error (the objective -gamma = -max|e|_before / max|e|_after), the
  // filter terms and the filters' FRFs on the grid.
  EXPECT_NEAR(ipopt.worst_error_after_m(), native.worst_error_after_m(),
              kObjectiveAgreement * native.worst_error_after_m());
  const ArrayXd f = Eigen::Map<const ArrayXd>(request->freq_hz().data(), request->freq_hz_size());
  double rho_difference = 0, frf_difference = 0;
  for (int a = 0; a < 2; ++a) {
    for (int i = 0; i < native.filters(a).terms_size(); ++i) {
      const auto &n = native.filters(a).terms(i), &p = ipopt.filters(a).terms(i);
      rho_difference = std::max({rho_difference, std::abs(n.rho1() - p.rho1()),
                                 std::abs(n.rho2() - p.rho2()) / (2 * n.zeta())});
    }
    const ArrayXcd fn = FilterFromTerms(native.filters(a), f, request->sample_time_s());
    const ArrayXcd fi = FilterFromTerms(ipopt.filters(a), f, request->sample_time_s());
    frf_difference = std::max(frf_difference, ((fn - fi).abs() / fn.abs()).maxCoeff());
  }
  std::printf(
      "native - ipopt: worst |e| %.3e relative, rho %.3e, FRF %.3e relative (max over "
      "the grid)\n",
      ipopt.worst_error_after_m() / native.worst_error_after_m() - 1, rho_difference,
      frf_difference);
  EXPECT_LT(rho_difference, kRhoAgreement);
  EXPECT_LT(frf_difference, kFrfAgreement);
}

// One actuator only, without the phase condition: the other filter stays 1, the bounds that are
// still asked for hold, and the error still falls.
TEST(ResonantFilter, PztOnlyDesignLeavesTheVcmFilterAtOne) {
  if (!HaveData()) GTEST_SKIP();
  HddBenchmarkOptions options;
  options.cases = {2, 5};
  options.stride = 10;
  auto request = LoadHddBenchmark(DataDir(), options);
  ASSERT_TRUE(request.ok());
  request->set_omit_spectra(true);
  request->set_actuators(v1::RESONANT_ACTUATORS_PZT);
  request->set_phase_condition(false);
  v1::ResonantFilterResult result;
  ASSERT_TRUE(Design(*request, &result).ok());
  ASSERT_TRUE(result.outcome().feasible()) << result.outcome().explanation();
  ASSERT_EQ(result.filters_size(), 2);
  EXPECT_EQ(result.filters(1).actuator(), "vcm");
  double pzt_action = 0;
  for (const auto& t : result.filters(0).terms())
    pzt_action += std::abs(t.rho1()) + std::abs(t.rho2());
  for (const auto& t : result.filters(1).terms()) {
    EXPECT_EQ(t.rho1(), 0.0);
    EXPECT_EQ(t.rho2(), 0.0);
  }
  EXPECT_GT(pzt_action, 0.0);
  EXPECT_TRUE(result.filters(1).filter().discrete().sections().empty());
  EXPECT_LT(result.worst_error_after_m(), result.worst_error_before_m());
  for (const auto& r : result.cases()) {
    EXPECT_GE(r.modulus_margin_after(), r.modulus_margin_bound() * (1 - 1e-8)) << r.name();
    EXPECT_LE(r.stroke_after_m(), r.stroke_limit_m() * (1 + 1e-8)) << r.name();
  }
}

// A small synthetic request for input checks.
v1::ResonantFilterRequest SmallRequest() {
  v1::ResonantFilterRequest r;
  r.set_sample_time_s(1e-4);
  const int K = 50;
  auto* c = r.add_cases();
  for (auto* p : {c->mutable_g_pzt(), c->mutable_g_vcm(), c->mutable_disturbance()}) {
    p->set_outputs(1);
    p->set_inputs(1);
  }
  for (int k = 0; k < K; ++k) {
    const double f = 100.0 + 90.0 * k;
    r.add_freq_hz(f);
    const Complex s(0, 2 * std::numbers::pi * f);
    const Complex g = 4e6 / (s * (s + 3000.0));
    c->mutable_g_pzt()->add_re(0.1 * g.real());
    c->mutable_g_pzt()->add_im(0.1 * g.imag());
    c->mutable_g_vcm()->add_re(0.9 * g.real());
    c->mutable_g_vcm()->add_im(0.9 * g.imag());
    c->mutable_disturbance()->add_re(1e-9 * (1 + (k == 20)));
    c->mutable_disturbance()->add_im(0);
  }
  return r;
}

TEST(ResonantFilter, SmallSyntheticDesignImprovesTheWorstError) {
  v1::ResonantFilterRequest request = SmallRequest();
  request.add_frequencies_hz(1900);
  v1::ResonantFilterResult result;
  Status s = Design(request, &result);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_TRUE(result.outcome().feasible());
  EXPECT_FALSE(result.frequencies_identified());
  EXPECT_LT(result.worst_error_after_m(), result.worst_error_before_m());
}

TEST(ResonantFilter, BadInputNamesTheFieldAndTheValue) {
  struct Row {
    std::string what;
    std::function<void(v1::ResonantFilterRequest*)> edit;
    std::string field;
    std::string message_part;
  };
  const std::vector<Row> rows = {
      {"grid not increasing", [](auto* r) { r->set_freq_hz(5, r->freq_hz(4)); }, "freq_hz[5]",
       "is not greater than the previous"},
      {"no cases", [](auto* r) { r->clear_cases(); }, "cases", "no plant case"},
      {"short FRF",
       [](auto* r) { r->mutable_cases(0)->mutable_g_vcm()->mutable_re()->RemoveLast(); },
       "cases[0].g_vcm.re", "has 49 values, expected 50"},
      {"NaN", [](auto* r) { r->mutable_cases(0)->mutable_disturbance()->set_im(7, std::nan("")); },
       "cases[0].disturbance.im[7]", "not finite"},
      {"other grid",
       [](auto* r) {
         auto* g = r->mutable_cases(0)->mutable_g_pzt();
         for (double f : r->freq_hz()) g->add_freq_hz(f);
         g->set_freq_hz(3, 1.5);
       },
       "cases[0].g_pzt.freq_hz[3]", "differs from the request's"},
      {"2x1 FRF", [](auto* r) { r->mutable_cases(0)->mutable_g_pzt()->set_outputs(2); },
       "cases[0].g_pzt", "expected 1 x 1"},
      {"no sample time", [](auto* r) { r->set_sample_time_s(0); }, "sample_time_s",
       "the filters need the controller's sample time"},
      {"above Nyquist", [](auto* r) { r->set_sample_time_s(2e-4); }, "freq_hz[49]",
       "above the Nyquist"},
      {"filter at Nyquist", [](auto* r) { r->add_frequencies_hz(5000); }, "frequencies_hz[0]",
       "is not in (0, Nyquist"},
      {"filter twice",
       [](auto* r) {
         r->add_frequencies_hz(1000);
         r->add_frequencies_hz(1000);
       },
       "frequencies_hz[1]", "given twice"},
      {"negative zeta", [](auto* r) { r->set_zeta_r(-0.1); }, "zeta_r", "-0.1"},
      {"bad actuators", [](auto* r) { r->set_actuators(static_cast<v1::ResonantActuators>(7)); },
       "actuators", "7"},
      {"tolerance 1", [](auto* r) { r->set_tolerance(1); }, "tolerance", "not in [0, 1)"},
      {"negative bin", [](auto* r) { r->set_spectrum_bin_hz(-1); }, "spectrum_bin_hz",
       "-1 is not a non-negative bin width"},
      {"zero disturbance",
       [](auto* r) {
         auto* d = r->mutable_cases(0)->mutable_disturbance();
         for (int k = 0; k < d->re_size(); ++k) d->set_re(k, 0);
       },
       "cases", "zero"},
  };
  for (const Row& row : rows) {
    v1::ResonantFilterRequest request = SmallRequest();
    row.edit(&request);
    v1::ResonantFilterResult result;
    const Status s = Design(request, &result);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << row.what;
    EXPECT_EQ(s.field(), row.field) << row.what << ": " << s.ToString();
    EXPECT_NE(s.message().find(row.message_part), std::string::npos)
        << row.what << ": " << s.ToString();
  }
}

int RunCommand(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The generated benchmark request (two cases, thinned) through the CLI's in-process path.
TEST(ResonantFilter, GeneratedRequestThroughTheCli) {
  if (!HaveData()) GTEST_SKIP();
  const std::string bin = std::string(SERVOTUNE_BINARY_DIR) + "/bin/";
  const std::string request = ::testing::TempDir() + "resonant_filter_request.json";
  const std::string out = ::testing::TempDir() + "resonant_filter_result.json";
  std::filesystem::remove(out);
  ASSERT_EQ(RunCommand(bin + "make_hdd_request --data " + DataDir() + " --cases 2,4 --stride 5 " +
                       "--omit-spectra --out " + request),
            0);
  ASSERT_EQ(RunCommand(bin + "servotune design resonant_filter --local --request " + request +
                       " --out " + out + " > /dev/null"),
            0);
  v1::ResonantFilterResult result;
  ASSERT_TRUE(ParseJson(Slurp(out), &result).ok());
  EXPECT_TRUE(result.outcome().feasible());
  ASSERT_EQ(result.cases_size(), 2);
  EXPECT_EQ(result.cases(1).name(), "case 4");
  EXPECT_LT(result.worst_error_after_m(), result.worst_error_before_m());
  EXPECT_EQ(result.filters(0).actuator(), "pzt");
  EXPECT_TRUE(result.filters(0).filter().has_discrete());

  // The bundled example (3 cases, every 20th point) stays a valid request.
  const std::string example_out = ::testing::TempDir() + "resonant_filter_example_result.json";
  ASSERT_EQ(RunCommand(bin + "servotune design resonant_filter --local --request " +
                       std::string(SERVOTUNE_SOURCE_DIR) +
                       "/deploy/examples/resonant_filter_request.json --out " + example_out +
                       " > /dev/null"),
            0);
  v1::ResonantFilterResult example;
  ASSERT_TRUE(ParseJson(Slurp(example_out), &example).ok());
  EXPECT_TRUE(example.outcome().feasible());
  EXPECT_EQ(example.cases_size(), 3);
  EXPECT_LT(example.worst_error_after_m(), example.worst_error_before_m());
}

// The whole benchmark through the CLI, checked by an independent numpy implementation
// (check_design.py: the returned biquad cascades against (6.14) at every point of every case).
TEST(ResonantFilter, FullDesignPassesTheIndependentNumpyCheck) {
  if (!HaveData()) GTEST_SKIP();
  if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const std::string bin = std::string(SERVOTUNE_BINARY_DIR) + "/bin/";
  // Named by process: another build tree may run the same test at the same time.
  const std::string stem =
      ::testing::TempDir() + "resonant_filter_full_" + std::to_string(getpid());
  const std::string request = stem + "_request.json";
  const std::string out = stem + "_result.json";
  std::filesystem::remove(out);
  ASSERT_EQ(
      RunCommand(bin + "make_hdd_request --data " + DataDir() + " --omit-spectra --out " + request),
      0);
  ASSERT_EQ(RunCommand(bin + "servotune design resonant_filter --local --request " + request +
                       " --out " + out + " > /dev/null"),
            0);
  EXPECT_EQ(RunCommand("/usr/bin/python3 " + std::string(SERVOTUNE_SOURCE_DIR) +
                       "/tests/resonant_filter/check_design.py " + request + " " + out),
            0);
  std::filesystem::remove(request);
  std::filesystem::remove(out);
}

}  // namespace
}  // namespace servotune::resonant_filter
