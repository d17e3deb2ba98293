// The dispatcher against a real job store (SQLite in a temp dir) and a real worker pool
// (servotune-worker processes running the test plugins); its answers go to a recording publisher
// instead of the bus. Checks the order of events the server guarantees (dispatcher.h).
#include "dispatcher.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "harness.h"
#include "servotune/v1/test_plugins.pb.h"
#include "sqlite_job_store.h"

namespace servotune::server {
namespace {

using namespace std::chrono_literals;
using bus::DesignState;

// Records every publication; at each one checks what the job store holds at that moment.
class RecordingPublisher : public DesignPublisher {
 public:
  explicit RecordingPublisher(JobStore* store) : store_(store) {}

  Status PublishStatus(const bus::DesignStatus& s) override {
    auto r = store_->Get(s.request_id);
    std::lock_guard lock(mutex_);
    statuses_.push_back(s);
    if (s.state == DesignState::kAccepted && !(r.ok() && r->has_value())) {
      violations_.push_back(s.request_id + ": accepted published before it was stored");
    }
    if (IsFinal(s.state) && s.state != DesignState::kRejected &&
        !(r.ok() && r->has_value() && (*r)->state != DesignState::kAccepted &&
          (*r)->state != DesignState::kRunning)) {
      violations_.push_back(s.request_id + ": final status published before it was stored");
    }
    changed_.notify_all();
    return Status::Ok();
  }

  Status PublishResult(const bus::DesignResult& result) override {
    auto r = store_->Get(result.request_id);
    std::lock_guard lock(mutex_);
    results_.push_back(result);
    if (!(r.ok() && r->has_value() && (*r)->state == DesignState::kDone &&
          (*r)->result == result.payload)) {
      violations_.push_back(result.request_id + ": result published before it was stored");
    }
    changed_.notify_all();
    return Status::Ok();
  }

  void Retire(const std::string&) override {}

  // Waits until `id` has a final status; returns it.
  bus::DesignStatus WaitFinal(const std::string& id, std::chrono::milliseconds timeout = 30s) {
    std::unique_lock lock(mutex_);
    bus::DesignStatus final_status;
    changed_.wait_for(lock, timeout, [&] {
      for (const auto& s : statuses_) {
        if (s.request_id == id && IsFinal(s.state)) {
          final_status = s;
          return true;
        }
      }
      return false;
    });
    return final_status;
  }

  std::vector<bus::DesignStatus> StatusesOf(const std::string& id) {
    std::lock_guard lock(mutex_);
    std::vector<bus::DesignStatus> out;
    for (const auto& s : statuses_) {
      if (s.request_id == id) out.push_back(s);
    }
    return out;
  }

  int ResultsOf(const std::string& id) {
    std::lock_guard lock(mutex_);
    int n = 0;
    for (const auto& r : results_) n += r.request_id == id;
    return n;
  }

  std::vector<std::string> violations() {
    std::lock_guard lock(mutex_);
    return violations_;
  }

 private:
  JobStore* store_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<bus::DesignStatus> statuses_;
  std::vector<bus::DesignResult> results_;
  std::vector<std::string> violations_;
};

class DispatcherTest : public ::testing::Test {
 protected:
  void SetUp() override { OpenStore(); }

  void OpenStore() {
    auto store = OpenSqliteJobStore(dir_.File("jobs.sqlite"));
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    store_ = std::move(*store);
    publisher_ = std::make_unique<RecordingPublisher>(store_.get());
  }

  void StartPool(int workers) {
    WorkerPoolOptions o;
    o.worker_executable = testing::BinDir() + "/servotune-worker";
    o.plugin_dir = testing::PluginDir();
    o.workers = workers;
    auto pool = WorkerPool::Start(o);
    ASSERT_TRUE(pool.ok()) << pool.status().ToString();
    pool_ = std::move(*pool);
  }

  std::unique_ptr<Dispatcher> NewDispatcher(std::chrono::milliseconds progress = 1000ms) {
    DispatcherOptions o;
    o.server_id = "test";
    o.max_payload_bytes = 1 << 20;
    o.progress_interval = progress;
    auto d = std::make_unique<Dispatcher>(o, store_.get(), pool_.get(), publisher_.get());
    EXPECT_TRUE(d->Start().ok());
    return d;
  }

  static bus::DesignRequest Sleep(const std::string& id, int ms, int interval_ms = 50) {
    v1::TestSleepRequest s;
    s.set_duration_ms(ms);
    s.set_progress_interval_ms(interval_ms);
    bus::DesignRequest r;
    r.request_id = id;
    r.plugin = "test_sleep";
    r.payload_type = "servotune.v1.TestSleepRequest";
    r.payload = s.SerializeAsString();
    return r;
  }

  testing::TempDir dir_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<RecordingPublisher> publisher_;
};

TEST(ValidateEnvelope, NamesTheFieldOfEachProblem) {
  const std::vector<PluginInfo> plugins = {
      {"test_noop", "0.1.0", "servotune.v1.TestNoopPayload", "servotune.v1.TestNoopPayload"}};
  bus::DesignRequest good;
  good.request_id = "r-1";
  good.plugin = "test_noop";
  good.payload_type = "servotune.v1.TestNoopPayload";
  good.payload = "xyz";
  const int64_t now = 1'000'000;
  EXPECT_TRUE(ValidateEnvelope(good, plugins, 10, now).ok());

  struct Case {
    const char* name;
    void (*spoil)(bus::DesignRequest*);
    StatusCode code;
    const char* field;
  };
  const Case cases[] = {
      {"empty id", [](bus::DesignRequest* r) { r->request_id.clear(); },
       StatusCode::kInvalidArgument, "request_id"},
      {"space in id", [](bus::DesignRequest* r) { r->request_id = "a b"; },
       StatusCode::kInvalidArgument, "request_id"},
      {"long id", [](bus::DesignRequest* r) { r->request_id = std::string(201, 'x'); },
       StatusCode::kInvalidArgument, "request_id"},
      {"api version", [](bus::DesignRequest* r) { r->api_version = 2; },
       StatusCode::kInvalidArgument, "api_version"},
      {"plugin", [](bus::DesignRequest* r) { r->plugin = "nope"; }, StatusCode::kNotFound,
       "plugin"},
      {"payload type", [](bus::DesignRequest* r) { r->payload_type = "servotune.v1.Other"; },
       StatusCode::kInvalidArgument, "payload_type"},
      {"payload size", [](bus::DesignRequest* r) { r->payload = std::string(11, 'x'); },
       StatusCode::kInvalidArgument, "payload"},
      {"data reference",
       [](bus::DesignRequest* r) {
         r->data.push_back({"FrfMeasurement", "m", "c"});
       },
       StatusCode::kInvalidArgument, "data"},
      {"deadline", [](bus::DesignRequest* r) { r->deadline_unix_ms = 999'999; },
       StatusCode::kDeadlineExceeded, "deadline_unix_ms"},
  };
  for (const Case& c : cases) {
    bus::DesignRequest r = good;
    c.spoil(&r);
    const Status st = ValidateEnvelope(r, plugins, 10, now);
    EXPECT_EQ(st.code(), c.code) << c.name << ": " << st.ToString();
    EXPECT_EQ(st.field(), c.field) << c.name << ": " << st.ToString();
  }
  // The limit is inclusive; the message says both sizes.
  bus::DesignRequest at_limit = good;
  at_limit.payload = std::string(10, 'x');
  EXPECT_TRUE(ValidateEnvelope(at_limit, plugins, 10, now).ok());
  at_limit.payload += "x";
  EXPECT_EQ(ValidateEnvelope(at_limit, plugins, 10, now).message(),
            "11 bytes is more than the server's limit of 10 bytes");
}

TEST_F(DispatcherTest, StoresBeforePublishingAndPublishesEachResultOnce) {
  StartPool(2);
  auto d = NewDispatcher();
  for (int i = 0; i < 6; ++i) d->Submit(Sleep("job-" + std::to_string(i), 100), bus::NowUnixMs());
  for (int i = 0; i < 6; ++i) {
    const std::string id = "job-" + std::to_string(i);
    EXPECT_EQ(publisher_->WaitFinal(id).state, DesignState::kDone) << id;
  }
  d->Stop();
  EXPECT_TRUE(publisher_->violations().empty()) << publisher_->violations().front();
  for (int i = 0; i < 6; ++i) {
    const std::string id = "job-" + std::to_string(i);
    EXPECT_EQ(publisher_->ResultsOf(id), 1) << id;
    auto r = store_->Get(id);
    ASSERT_TRUE(r.ok() && r->has_value());
    EXPECT_TRUE((*r)->published) << id;
    EXPECT_EQ((*r)->attempts, 1);
    const auto statuses = publisher_->StatusesOf(id);
    ASSERT_GE(statuses.size(), 3u);
    EXPECT_EQ(statuses.front().state, DesignState::kAccepted);
    EXPECT_EQ(statuses.back().state, DesignState::kDone);
  }
}

// The worker pool's size is the one figure of concurrency: with two workers, two of three
// requests run at once and the third waits in the queue.
TEST_F(DispatcherTest, RunsAsManyRequestsAtOnceAsThePoolHasWorkers) {
  StartPool(2);
  auto d = NewDispatcher();
  for (int i = 0; i < 3; ++i) d->Submit(Sleep("c-" + std::to_string(i), 600), bus::NowUnixMs());
  int most_busy = 0;
  bool two_running_one_waiting = false;
  for (int i = 0; i < 500 && publisher_->StatusesOf("c-2").size() < 3; ++i) {
    const Dispatcher::Load load = d->load();
    EXPECT_EQ(load.workers, 2);
    most_busy = std::max(most_busy, load.busy);
    two_running_one_waiting = two_running_one_waiting || (load.busy == 2 && load.queued == 1);
    std::this_thread::sleep_for(10ms);
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(publisher_->WaitFinal("c-" + std::to_string(i)).state, DesignState::kDone);
  }
  EXPECT_EQ(most_busy, 2);
  EXPECT_TRUE(two_running_one_waiting);
}

TEST_F(DispatcherTest, DuplicateOfAFinishedRequestIsAnsweredFromTheStoreWithoutRunning) {
  StartPool(1);
  auto d = NewDispatcher();
  const bus::DesignRequest r = Sleep("once", 50);
  const int64_t sent = bus::NowUnixMs();
  d->Submit(r, sent);
  ASSERT_EQ(publisher_->WaitFinal("once").state, DesignState::kDone);
  // The original sample again (a redelivery, sent before the answer): the durable copy answers it.
  d->Submit(r, sent);
  // A new caller with the same id, after the end: answered again from the store.
  d->Submit(r, bus::NowUnixMs() + 1);
  std::this_thread::sleep_for(300ms);
  d->Stop();
  EXPECT_EQ(publisher_->ResultsOf("once"), 2);
  auto stored = store_->Get("once");
  ASSERT_TRUE(stored.ok() && stored->has_value());
  EXPECT_EQ((*stored)->attempts, 1) << "a duplicate never runs";
}

TEST_F(DispatcherTest, CancelOfAQueuedRequestEndsItWithoutRunningIt) {
  StartPool(1);
  auto d = NewDispatcher();
  d->Submit(Sleep("first", 1000), bus::NowUnixMs());
  d->Submit(Sleep("second", 1000), bus::NowUnixMs());
  d->Cancel({"second", "tester", "not needed"});
  const bus::DesignStatus s = publisher_->WaitFinal("second", 5s);
  EXPECT_EQ(s.state, DesignState::kCancelled);
  EXPECT_EQ(s.message, "cancelled by tester: not needed");
  // And a running one, within a progress interval of the plugin (50 ms) plus the worker's round
  // trip.
  d->Cancel({"first", "tester", ""});
  EXPECT_EQ(publisher_->WaitFinal("first", 5s).state, DesignState::kCancelled);
  d->Stop();
  auto second = store_->Get("second");
  ASSERT_TRUE(second.ok() && second->has_value());
  EXPECT_EQ((*second)->state, DesignState::kCancelled);
  EXPECT_EQ((*second)->attempts, 0);
}

TEST_F(DispatcherTest, StopLeavesRunningWorkForTheNextStart) {
  StartPool(1);
  {
    auto d = NewDispatcher();
    d->Submit(Sleep("long", 1500), bus::NowUnixMs());
    d->Submit(Sleep("queued", 50), bus::NowUnixMs());
    std::this_thread::sleep_for(300ms);
    d->Stop();
  }
  auto unfinished = store_->Unfinished();
  ASSERT_TRUE(unfinished.ok());
  ASSERT_EQ(unfinished->size(), 2u);
  auto d = NewDispatcher();  // resumes both
  EXPECT_EQ(publisher_->WaitFinal("long").state, DesignState::kDone);
  EXPECT_EQ(publisher_->WaitFinal("queued").state, DesignState::kDone);
  d->Stop();
  auto long_job = store_->Get("long");
  ASSERT_TRUE(long_job.ok() && long_job->has_value());
  EXPECT_EQ((*long_job)->attempts, 2);
  EXPECT_EQ(publisher_->ResultsOf("long"), 1);
}

TEST_F(DispatcherTest, QuietPluginStillGetsARunningStatusEveryProgressInterval) {
  StartPool(1);
  auto d = NewDispatcher(200ms);
  d->Submit(Sleep("quiet", 1200, 5000), bus::NowUnixMs());  // reports once, at the start
  ASSERT_EQ(publisher_->WaitFinal("quiet").state, DesignState::kDone);
  d->Stop();
  int running = 0;
  for (const auto& s : publisher_->StatusesOf("quiet")) running += s.state == DesignState::kRunning;
  // 1.2 s at one heartbeat per 200 ms: about 6; at least 4 leaves room for a loaded machine.
  EXPECT_GE(running, 4);
}

TEST_F(DispatcherTest, UnknownCancelIsAnsweredNotFound) {
  StartPool(1);
  auto d = NewDispatcher();
  d->Cancel({"nobody", "tester", ""});
  const bus::DesignStatus s = publisher_->WaitFinal("nobody", 5s);
  EXPECT_EQ(s.state, DesignState::kRejected);
  EXPECT_EQ(s.code, static_cast<int32_t>(StatusCode::kNotFound));
  d->Stop();
}

}  // namespace
}  // namespace servotune::server
