// The two halves of a run on a worker (worker_run.h), each on its own: the cancel/deadline state
// machine (StopControl) on a clock the test sets, and the reading of a worker's frames (JobFrames)
// on frames the real protocol encoder wrote. The whole run against real worker processes is
// worker_pool_test.
#include "worker_run.h"

#include <gtest/gtest.h>

#include <vector>

namespace servotune::server {
namespace {

using std::chrono::milliseconds;
using Step = StopControl::Step;

const Clock::time_point t0 = Clock::now();

TEST(StopControl, RunsOnUntilTheDeadlineThenAsksToStopThenKillsAfterTheGrace) {
  StopControl stop(t0 + milliseconds(100), milliseconds(50));
  EXPECT_EQ(stop.Next(t0, {}), Step::kContinue);
  EXPECT_EQ(stop.Next(t0 + milliseconds(99), {}), Step::kContinue);
  EXPECT_FALSE(stop.stopping());
  EXPECT_EQ(stop.Next(t0 + milliseconds(100), {}), Step::kSendCancel);
  EXPECT_EQ(stop.reason(), StatusCode::kDeadlineExceeded);
  EXPECT_EQ(stop.kill_at(), t0 + milliseconds(150));
  EXPECT_EQ(stop.Next(t0 + milliseconds(149), {}), Step::kContinue);  // the cancel goes out once
  EXPECT_EQ(stop.Next(t0 + milliseconds(150), {}), Step::kKill);
}

TEST(StopControl, ACancelComesBeforeTheDeadlineAndIsPolledOnlyUntilItIsSent) {
  int polls = 0;
  bool cancel = false;
  const WorkCancelledFn cancelled = [&] {
    ++polls;
    return cancel;
  };
  StopControl stop(t0 + milliseconds(100), milliseconds(500));
  EXPECT_EQ(stop.Next(t0, cancelled), Step::kContinue);
  cancel = true;
  // At the deadline too: the caller's cancel is the reason given.
  EXPECT_EQ(stop.Next(t0 + milliseconds(200), cancelled), Step::kSendCancel);
  EXPECT_EQ(stop.reason(), StatusCode::kCancelled);
  EXPECT_EQ(polls, 2);
  EXPECT_EQ(stop.Next(t0 + milliseconds(300), cancelled), Step::kContinue);
  EXPECT_EQ(stop.Next(t0 + milliseconds(700), cancelled), Step::kKill);
  EXPECT_EQ(polls, 2);
}

TEST(StopControl, WakesByTheNextDeadlineOrKillTimeWithinAPollTick) {
  StopControl stop(t0 + milliseconds(5), milliseconds(1000));
  EXPECT_EQ(stop.WakeBy(t0), t0 + milliseconds(5));
  EXPECT_EQ(stop.WakeBy(t0 - milliseconds(100)), t0 - milliseconds(80));  // the 20 ms tick
  EXPECT_EQ(stop.Next(t0 + milliseconds(5), {}), Step::kSendCancel);
  EXPECT_EQ(stop.WakeBy(t0 + milliseconds(5)), t0 + milliseconds(25));
  EXPECT_EQ(stop.WakeBy(t0 + milliseconds(995)), t0 + milliseconds(1005));  // the kill time
}

protocol::Frame MakeFrame(protocol::FrameType type, std::string body) { return {type, body}; }

TEST(JobFrames, PassesOnProgressOfItsJobAndReturnsItsResult) {
  struct Report {
    double progress;
    int64_t iteration;
    std::string message;
  };
  std::vector<Report> reports;
  const WorkProgressFn progress = [&](double p, int64_t it, double, std::string_view m) {
    reports.push_back({p, it, std::string(m)});
  };
  JobFrames frames(7, progress);
  auto f = MakeFrame(protocol::FrameType::kStarted, protocol::EncodeJob(6));  // an earlier job
  ASSERT_TRUE(frames.Handle(f, true).ok());
  EXPECT_FALSE(frames.started());
  f = MakeFrame(protocol::FrameType::kStarted, protocol::EncodeJob(7));
  ASSERT_FALSE(frames.Handle(f, true)->has_value());
  EXPECT_TRUE(frames.started());

  f = MakeFrame(protocol::FrameType::kProgress, protocol::EncodeProgress({7, 0.25, 3, 1.5, "a"}));
  ASSERT_FALSE(frames.Handle(f, true)->has_value());
  f = MakeFrame(protocol::FrameType::kProgress, protocol::EncodeProgress({6, 0.5, 4, 1.0, "old"}));
  ASSERT_FALSE(frames.Handle(f, true)->has_value());
  f = MakeFrame(protocol::FrameType::kProgress, protocol::EncodeProgress({7, 0.75, 5, 1.0, "b"}));
  ASSERT_FALSE(frames.Handle(f, /*pass_progress=*/false)->has_value());  // stopping: dropped
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0].progress, 0.25);
  EXPECT_EQ(reports[0].iteration, 3);
  EXPECT_EQ(reports[0].message, "a");

  f = MakeFrame(protocol::FrameType::kResult,
                protocol::EncodeResultPrefix(6, Status::Ok()) + "stale");
  ASSERT_FALSE(frames.Handle(f, true)->has_value());
  f = MakeFrame(protocol::FrameType::kResult,
                protocol::EncodeResultPrefix(7, Status::Ok()) + "RESULT BYTES");
  auto answer = frames.Handle(f, true);
  ASSERT_TRUE(answer.ok() && answer->has_value());
  EXPECT_TRUE((*answer)->status.ok());
  EXPECT_EQ((*answer)->result, "RESULT BYTES");
}

TEST(JobFrames, KeepsThePluginsErrorAndRefusesFramesAWorkerMustNotSend) {
  JobFrames frames(3, {});
  auto f = MakeFrame(protocol::FrameType::kResult,
                     protocol::EncodeResultPrefix(
                         3, StatusAt(StatusCode::kInfeasible, "notches[1]", "no notch fits")) +
                         "ignored");
  auto answer = frames.Handle(f, true);
  ASSERT_TRUE(answer.ok() && answer->has_value());
  EXPECT_EQ((*answer)->status.code(), StatusCode::kInfeasible);
  EXPECT_EQ((*answer)->status.field(), "notches[1]");
  EXPECT_EQ((*answer)->status.message(), "no notch fits");
  EXPECT_TRUE((*answer)->result.empty());

  f = MakeFrame(protocol::FrameType::kCancel, protocol::EncodeJob(3));
  auto refused = frames.Handle(f, true);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kInternal);
  EXPECT_NE(refused.status().message().find("unexpected cancel frame"), std::string::npos);
  f = MakeFrame(protocol::FrameType::kProgress, "short");
  EXPECT_EQ(frames.Handle(f, true).status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace servotune::server
