// The dispatcher's queue of accepted requests (job_queue.h): run order (priority, then arrival),
// a cancel that takes a queued job out, Close() ending the run threads.
#include "job_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace servotune::server {
namespace {

std::shared_ptr<Job> NewJob(const std::string& id, int32_t priority) {
  auto job = std::make_shared<Job>();
  job->record.request_id = id;
  job->record.priority = priority;
  return job;
}

TEST(JobQueue, HandsOutTheHighestPriorityFirstAndEqualsInArrivalOrder) {
  JobQueue jobs;
  jobs.Push(NewJob("low", 0));
  jobs.Push(NewJob("high-1", 5));
  jobs.Push(NewJob("mid", 2));
  jobs.Push(NewJob("high-2", 5));
  EXPECT_EQ(jobs.queued(), 4u);
  std::vector<std::string> order;
  for (int i = 0; i < 4; ++i) order.push_back(jobs.Pop()->record.request_id);
  EXPECT_EQ(order, (std::vector<std::string>{"high-1", "high-2", "mid", "low"}));
  EXPECT_EQ(jobs.queued(), 0u);
  EXPECT_EQ(jobs.running(), 4);
  EXPECT_EQ(jobs.Running().size(), 4u);
}

TEST(JobQueue, AJobIsActiveUntilDoneAndOnlyAQueuedOneCanBeRemoved) {
  JobQueue jobs;
  jobs.Push(NewJob("a", 0));
  jobs.Push(NewJob("b", 0));
  const std::shared_ptr<Job> a = jobs.Pop();
  const std::shared_ptr<Job> b = jobs.Find("b");
  ASSERT_NE(b, nullptr);
  EXPECT_FALSE(jobs.RemoveIfQueued(a));  // running: the worker pool stops it instead
  EXPECT_TRUE(jobs.RemoveIfQueued(b));
  EXPECT_EQ(jobs.Find("b"), nullptr);
  EXPECT_EQ(jobs.Find("a"), a);
  EXPECT_EQ(jobs.Running(), (std::vector<std::shared_ptr<Job>>{a}));
  jobs.Done(*a);
  EXPECT_EQ(jobs.Find("a"), nullptr);
  EXPECT_EQ(jobs.running(), 0);
}

TEST(JobQueue, CloseEndsEveryWaitingPopAndKeepsTheQueuedJobs) {
  JobQueue jobs;
  std::vector<std::thread> runners;
  std::atomic<int> ended{0};
  for (int i = 0; i < 3; ++i) {
    runners.emplace_back([&] {
      while (std::shared_ptr<Job> job = jobs.Pop()) jobs.Done(*job);
      ended += 1;
    });
  }
  jobs.Push(NewJob("served", 0));
  while (jobs.Find("served") != nullptr) std::this_thread::yield();
  jobs.Close();
  for (auto& t : runners) t.join();
  EXPECT_EQ(ended.load(), 3);
  jobs.Push(NewJob("after", 0));  // stays for the next start (the job store has it)
  EXPECT_EQ(jobs.Pop(), nullptr);
  EXPECT_EQ(jobs.queued(), 1u);
}

}  // namespace
}  // namespace servotune::server
