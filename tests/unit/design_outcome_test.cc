// The one result contract's sdk side (issue 13): reading a result's DesignOutcome from its bytes
// alone, the solvers' summaries as SolverSummary, the request defaults, and the text helpers.
#include "servotune/sdk/design_outcome.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "servotune/sdk/request_defaults.h"
#include "servotune/sdk/solver_summary_proto.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/analysis.pb.h"
#include "servotune/v1/peak_filter.pb.h"
#include "servotune/v1/test_plugins.pb.h"

namespace servotune {
namespace {

TEST(ReadOutcome, FindsFieldHundredAmongTheOthers) {
  v1::PeakFilterResult result;
  result.add_rms_error_before(1.5);
  result.add_axes()->set_name("x");
  result.set_total_time_s(0.25);
  v1::DesignOutcome* outcome = result.mutable_outcome();
  outcome->set_feasible(false);
  outcome->set_explanation("x: circle fails");
  outcome->set_report("peak_filter ...\n");
  AddMetric(outcome, "error_rms", "m", 2e-6, 1e-6, v1::Metric::LOWER, "x");
  auto read = ReadOutcome(result.SerializeAsString());
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  ASSERT_TRUE(read->has_value());
  EXPECT_FALSE((*read)->feasible());
  EXPECT_EQ((*read)->explanation(), "x: circle fails");
  EXPECT_EQ((*read)->report(), "peak_filter ...\n");
  ASSERT_EQ((*read)->metrics_size(), 1);
  EXPECT_EQ((*read)->metrics(0).name(), "error_rms");
  EXPECT_EQ((*read)->metrics(0).scope(), "x");
  EXPECT_EQ((*read)->metrics(0).before(), 2e-6);
  EXPECT_EQ((*read)->metrics(0).after(), 1e-6);
  EXPECT_EQ((*read)->metrics(0).better(), v1::Metric::LOWER);
}

TEST(ReadOutcome, EveryResultMessageHasItAtTheSameNumber) {
  for (const google::protobuf::Descriptor* d :
       {v1::PeakFilterResult::descriptor(), v1::AnalysisResult::descriptor(),
        v1::TestSleepResult::descriptor(), v1::TestNoopPayload::descriptor()}) {
    const google::protobuf::FieldDescriptor* f = d->FindFieldByNumber(kOutcomeFieldNumber);
    ASSERT_NE(f, nullptr) << d->full_name();
    EXPECT_EQ(f->name(), "outcome") << d->full_name();
    EXPECT_EQ(f->message_type(), v1::DesignOutcome::descriptor()) << d->full_name();
  }
}

TEST(ReadOutcome, AbsentIsNulloptAndGarbageAnError) {
  v1::TestNoopPayload echo;
  echo.set_data("hello");
  auto absent = ReadOutcome(echo.SerializeAsString());
  ASSERT_TRUE(absent.ok());
  EXPECT_FALSE(absent->has_value());
  auto empty = ReadOutcome("");
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(empty->has_value());
  EXPECT_FALSE(ReadOutcome(std::string("\xff\xff\xff\xff\xff", 5)).ok());
  // A length that runs past the end.
  EXPECT_FALSE(ReadOutcome(std::string("\xa2\x06\x10", 3)).ok());
}

TEST(ReadOutcome, AnOutcomeGivenTwiceMergesAsProtobufDoes) {
  v1::DesignOutcome first, second;
  first.set_report("first\n");
  second.set_feasible(true);
  v1::TestNoopPayload a, b;
  *a.mutable_outcome() = first;
  *b.mutable_outcome() = second;
  auto read = ReadOutcome(a.SerializeAsString() + b.SerializeAsString());
  ASSERT_TRUE(read.ok() && read->has_value());
  EXPECT_TRUE((*read)->feasible());
  EXPECT_EQ((*read)->report(), "first\n");
}

TEST(SolverSummaryProto, TerminationsInTheSdksWords) {
  ga::NelderMeadSummary nm;
  nm.termination = ga::NelderMeadTermination::kConverged;
  nm.iterations = 440;
  nm.cost = 117.3;
  v1::SolverSummary proto;
  ga::ToProto(nm, &proto);
  EXPECT_EQ(proto.solver(), "nelder_mead");
  EXPECT_EQ(proto.termination(), "converged");
  EXPECT_EQ(proto.iterations(), 440);
  EXPECT_EQ(proto.objective(), 117.3);
  EXPECT_FALSE(proto.full_report().empty());

  ccp::BisectionSummary bisection;
  bisection.feasible = true;
  bisection.converged = true;
  bisection.alpha = 6.9e6;
  ccp::ToProto(bisection, conic::Backend::kIpopt, 123, 0.5, &proto);
  EXPECT_EQ(proto.solver(), "ipopt");
  EXPECT_EQ(proto.termination(), "converged");
  EXPECT_EQ(proto.iterations(), 123);
  EXPECT_EQ(proto.objective(), 6.9e6);
  EXPECT_EQ(proto.message(), bisection.BriefReport());
  bisection.converged = false;
  ccp::ToProto(bisection, conic::Backend::kNative, 0, 0, &proto);
  EXPECT_EQ(proto.termination(), "iteration_limit");
  bisection.feasible = false;
  ccp::ToProto(bisection, conic::Backend::kNative, 0, 0, &proto);
  EXPECT_EQ(proto.termination(), "infeasible");

  ccp::Summary summary;
  summary.termination = ccp::Termination::kTrustRegionCollapsed;
  summary.solver_iterations = 281;
  summary.final_objective = -3.3;
  ccp::ToProto(summary, conic::Backend::kNative, &proto);
  EXPECT_EQ(proto.solver(), "native");
  EXPECT_EQ(proto.termination(), ccp::TerminationName(ccp::Termination::kTrustRegionCollapsed));
  EXPECT_EQ(proto.iterations(), 281);
  EXPECT_EQ(proto.objective(), -3.3);

  SkippedToProto("nelder_mead", &proto);
  EXPECT_EQ(proto.termination(), "skipped");
}

TEST(SolverSummaryProto, AddSolvesSumsAndKeepsTheFirstFailure) {
  v1::SolverSummary total, a, b, c;
  a.set_solver("native");
  a.set_termination("converged");
  a.set_iterations(10);
  a.set_solve_time_s(0.5);
  a.set_message("axis x");
  b = a;
  b.set_termination("infeasible");
  b.set_message("axis y");
  c = a;
  c.set_termination("iteration_limit");
  for (const auto* part : {&a, &b, &c}) AddSolves(*part, &total);
  EXPECT_EQ(total.solver(), "native");
  EXPECT_EQ(total.termination(), "infeasible");
  EXPECT_EQ(total.iterations(), 30);
  EXPECT_DOUBLE_EQ(total.solve_time_s(), 1.5);
  EXPECT_EQ(total.message(), "axis x\naxis y\naxis x");
}

TEST(SolverSummaryProto, ConicBackendFromTheRequest) {
  EXPECT_EQ(*conic::BackendFromProto(v1::CONIC_BACKEND_NATIVE, "backend"), conic::Backend::kNative);
  EXPECT_EQ(*conic::BackendFromProto(v1::CONIC_BACKEND_IPOPT, "backend"), conic::Backend::kIpopt);
  // DEFAULT is the plugin's to resolve (request_defaults.h); an unknown value names the field.
  auto unresolved = conic::BackendFromProto(v1::CONIC_BACKEND_DEFAULT, "backend");
  EXPECT_EQ(unresolved.status().field(), "backend");
  auto unknown = conic::BackendFromProto(static_cast<v1::ConicBackend>(7), "solver.backend");
  EXPECT_EQ(unknown.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(unknown.status().field(), "solver.backend");
  EXPECT_NE(unknown.status().message().find("7"), std::string::npos);
}

TEST(RequestDefaults, ZeroTakesTheDefaultAndAGivenValueIsChecked) {
  constexpr Default<double> beta{"beta", 2.0};
  EXPECT_EQ(OrDefault(0.0, beta), 2.0);
  EXPECT_EQ(OrDefault(3.5, beta), 3.5);
  auto greater_than_one = [](double v) { return v > 1; };
  EXPECT_EQ(*CheckedOrDefault(0.0, beta, "is not greater than 1", greater_than_one), 2.0);
  EXPECT_EQ(*CheckedOrDefault(1.5, beta, "is not greater than 1", greater_than_one), 1.5);
  auto low = CheckedOrDefault(0.5, beta, "is not greater than 1", greater_than_one);
  EXPECT_EQ(low.status().field(), "beta");
  EXPECT_EQ(low.status().message(), "0.5 is not greater than 1");
  // NaN and infinities never pass, whatever the predicate says.
  auto always = [](double) { return true; };
  EXPECT_EQ(CheckedOrDefault(std::nan(""), beta, "is not finite", always).status().message(),
            "NaN is not finite");
  EXPECT_FALSE(CheckedOrDefault(std::numeric_limits<double>::infinity(), beta, "", always).ok());
  constexpr Default<int> filters{"n_filters", 8};
  auto negative = CheckedOrDefault(-3, filters, "is negative", [](int v) { return v > 0; });
  EXPECT_EQ(negative.status().message(), "-3 is negative");
  constexpr Default<bool> stroke{"stroke_limit", true};
  EXPECT_TRUE(OrDefault(false, false, stroke));  // absent: the default
  EXPECT_FALSE(OrDefault(true, false, stroke));  // given false
  constexpr Default<std::string_view> mode{"mode", "basis"};
  EXPECT_EQ(OrDefault(std::string(), mode), "basis");
  EXPECT_EQ(OrDefault(std::string("lifted"), mode), "lifted");
}

TEST(Text, NumberIsTheShortestRoundTrip) {
  EXPECT_EQ(Number(12.5), "12.5");
  EXPECT_EQ(Number(0.1), "0.1");
  EXPECT_EQ(Number(1e-7), "1e-07");
  EXPECT_EQ(std::stod(Number(2.0 / 3.0)), 2.0 / 3.0);
  EXPECT_EQ(Number(-std::numeric_limits<double>::infinity()), "-Infinity");
  EXPECT_EQ(Number(std::nan("")), "NaN");
  EXPECT_EQ(Indexed("cases", 3), "cases[3]");
  EXPECT_EQ(Indexed("cases[3].g_vcm.re", 17), "cases[3].g_vcm.re[17]");
}

}  // namespace
}  // namespace servotune
