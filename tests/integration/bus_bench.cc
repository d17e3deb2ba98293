// Bus benchmarks (issue 3): a real servotuned (2 workers) on a loopback DDS domain of its own, this
// process as the client.
//   1. round trip of a test_noop request (submit -> result), p50 / p99, next to `ddsperf ping` on
//   the
//      same loopback configuration in the same run (12-byte and 7 MB samples);
//   2. throughput of small requests with 2 workers (test_noop, and the bundled analysis example
//   when
//      the analysis plugin is built), requests per minute;
//   3. a 7 MB request: time from submit to result.
// Usage: bus_bench [--quick]   (prints a table; not run by ctest)
#include <google/protobuf/util/json_util.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "harness.h"
#include "servotune/bus/design_client.h"
#include "servotune/v1/analysis.pb.h"
#include "servotune/v1/test_plugins.pb.h"

namespace servotune::testing {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// `ddsperf -i <domain> -D <s> ping [size S]` against a `pong` process, both on the bundled loopback
// configuration; returns the median of ddsperf's per-second p50 and p99 lines [us].
constexpr int kDdsperfWarmupLines = 2;

struct PingFigures {
  double p50_us = 0, p99_us = 0;
  int lines = 0;
};

PingFigures DdsperfPing(const TempDir& dir, int domain, int seconds, const std::string& size) {
  const std::string ddsperf = "/usr/bin/ddsperf";
  PingFigures f;
  if (!std::filesystem::exists(ddsperf)) return f;
  const std::string tag = "ddsperf-" + std::to_string(domain) + "-" + size;
  const std::string dom = std::to_string(domain);
  auto pong = ChildProcess::Start({ddsperf, "-i", dom, "-D", std::to_string(seconds + 3), "pong"},
                                  dir.File(tag + "-pong.out"), dir.File(tag + "-pong.err"));
  std::vector<std::string> ping = {ddsperf, "-i", dom, "-D", std::to_string(seconds), "ping"};
  if (!size.empty()) ping.insert(ping.end(), {"size", size});
  auto pinger = ChildProcess::Start(ping, dir.File(tag + "-ping.out"), dir.File(tag + "-ping.err"));
  pinger->Wait(std::chrono::seconds(seconds + 20));
  pong->Signal(SIGTERM);
  pong->Wait(5s);
  // "... size 12 mean 14.792us min 7.849us 50% 14.442us 90% 14.792us 99% 25.353us max ..."
  const std::regex line(
      R"(size (\d+) mean [\d.]+us min [\d.]+us 50% ([\d.]+)us 90% [\d.]+us 99% ([\d.]+)us)");
  std::vector<double> p50, p99;
  const std::string out = ReadFile(dir.File(tag + "-ping.out"));
  int seen = 0;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), line); it != std::sregex_iterator();
       ++it) {
    if (++seen <= kDdsperfWarmupLines) continue;  // discovery and first large-sample allocations
    p50.push_back(std::stod((*it)[2]));
    p99.push_back(std::stod((*it)[3]));
  }
  f.lines = static_cast<int>(p50.size());
  f.p50_us = Percentile(p50, 0.5);
  f.p99_us = Percentile(p99, 0.5);
  return f;
}

class Bench {
 public:
  explicit Bench(bool quick) : quick_(quick) {}

  int Run() {
    setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(server_domain_.id()).c_str(), 1);
    unsetenv("CYCLONEDDS_URI");
    const std::string loopback =
        std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/cyclonedds-loopback.xml";

    // ddsperf first, alone on the machine (2 cores: nothing else runs meanwhile).
    setenv("CYCLONEDDS_URI", ("file://" + loopback).c_str(), 1);
    const PingFigures ping_small = DdsperfPing(dir_, ddsperf_domain_.id(), quick_ ? 5 : 8, "");
    const PingFigures ping_big = DdsperfPing(dir_, ddsperf_domain_.id(), quick_ ? 5 : 8, "7MiB");
    unsetenv("CYCLONEDDS_URI");

    ServerProcess server(dir_, {"--workers", "2", "--log-level", "warn"});
    server.Start();
    auto client = bus::DesignClient::Open(bus::BusOptions{}, "bus-bench");
    if (!client.ok()) return Fail(client.status());
    client_ = std::move(*client);
    if (auto s = client_->WaitForServer(30s, "test_noop"); !s.ok()) return Fail(s.status());

    v1::TestNoopPayload small;
    small.set_data(std::string(16, 'x'));
    const std::string small_payload = small.SerializeAsString();

    // 1. Round trip, one request at a time.
    const int warmup = quick_ ? 20 : 100, n = quick_ ? 200 : 2000;
    std::vector<double> rtt_ms;
    for (int i = 0; i < warmup + n; ++i) {
      const auto t0 = Clock::now();
      auto p = RoundTrip("test_noop", "servotune.v1.TestNoopPayload", small_payload, 30s);
      if (!p.ok()) return Fail(p.status());
      if (i >= warmup) rtt_ms.push_back(Ms(Clock::now() - t0));
    }

    // 2. Throughput with 2 workers, 32 requests in flight.
    const double noop_per_min =
        Throughput("test_noop", "servotune.v1.TestNoopPayload", small_payload, quick_ ? 500 : 4000);
    double analysis_per_min = 0;
    size_t analysis_bytes = 0;
    const std::string example =
        std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/analysis_request.json";
    if (HavePlugin("analysis") && std::filesystem::exists(example)) {
      v1::AnalysisRequest request;
      if (google::protobuf::util::JsonStringToMessage(ReadFile(example), &request).ok()) {
        const std::string payload = request.SerializeAsString();
        analysis_bytes = payload.size();
        analysis_per_min =
            Throughput("analysis", "servotune.v1.AnalysisRequest", payload, quick_ ? 100 : 600);
      }
    }

    // 3. 7 MB requests (the size of a 9-case HDD FRF set), one at a time.
    v1::TestNoopPayload big;
    std::mt19937_64 rng(7);
    std::string data(7 * 1024 * 1024, '\0');
    for (auto& c : data) c = static_cast<char>(rng());
    big.set_data(data);
    const std::string big_payload = big.SerializeAsString();
    std::vector<double> big_ms;
    for (int i = 0; i < (quick_ ? 3 : 10); ++i) {
      const auto t0 = Clock::now();
      auto p = RoundTrip("test_noop", "servotune.v1.TestNoopPayload", big_payload, 120s);
      if (!p.ok()) return Fail(p.status());
      if (p->result->payload != big_payload) {
        return Fail({StatusCode::kInternal, "the 7 MB echo came back different"});
      }
      big_ms.push_back(Ms(Clock::now() - t0));
    }
    server.Stop();

    double load[3] = {0, 0, 0};
    getloadavg(load, 3);
    std::printf("bus benchmarks (servotuned, 2 workers, loopback Cyclone DDS, %s)\n",
                loopback.c_str());
    std::printf("  machine: %ld cores, load average %.1f / %.1f / %.1f (1 / 5 / 15 min)\n",
                sysconf(_SC_NPROCESSORS_ONLN), load[0], load[1], load[2]);
    std::printf("  ddsperf ping 12 B          p50 %9.1f us  p99 %9.1f us  (%d one-second lines)\n",
                ping_small.p50_us, ping_small.p99_us, ping_small.lines);
    std::printf("  ddsperf ping 7 MiB         p50 %9.1f us  p99 %9.1f us  (%d one-second lines)\n",
                ping_big.p50_us, ping_big.p99_us, ping_big.lines);
    std::printf(
        "  test_noop round trip       p50 %9.1f us  p99 %9.1f us  (n = %d; %.0fx ddsperf p50)\n",
        1000 * Percentile(rtt_ms, 0.5), 1000 * Percentile(rtt_ms, 0.99), n,
        ping_small.p50_us > 0 ? 1000 * Percentile(rtt_ms, 0.5) / ping_small.p50_us : 0.0);
    std::printf("  throughput test_noop       %9.0f requests/min (16-byte payload, 32 in flight)\n",
                noop_per_min);
    if (analysis_bytes > 0) {
      std::printf(
          "  throughput analysis        %9.0f requests/min (bundled 2x2 example, %zu-byte "
          "payload)\n",
          analysis_per_min, analysis_bytes);
    } else {
      std::printf("  throughput analysis        (analysis plugin not built)\n");
    }
    std::printf(
        "  7 MiB test_noop            p50 %9.1f ms  max %9.1f ms  (submit -> result, n = %zu)\n",
        Percentile(big_ms, 0.5), *std::max_element(big_ms.begin(), big_ms.end()), big_ms.size());
    return 0;
  }

 private:
  StatusOr<bus::RequestProgress> RoundTrip(const std::string& plugin, const std::string& type,
                                           const std::string& payload,
                                           std::chrono::milliseconds timeout) {
    bus::DesignRequest r = NewRequest(plugin, type, payload);
    if (Status st = client_->Submit(r); !st.ok()) return st;
    auto p = client_->Wait(r.request_id, timeout);
    client_->Forget(r.request_id);
    if (!p.ok()) return p.status();
    if (Status st = p->status->error(); !st.ok()) return st;
    return p;
  }

  // Completed requests per minute with `window` requests in flight.
  double Throughput(const std::string& plugin, const std::string& type, const std::string& payload,
                    int total, int window = 32) {
    std::set<std::string> in_flight;
    int submitted = 0, completed = 0, failed = 0;
    const auto t0 = Clock::now();
    while (completed < total) {
      while (static_cast<int>(in_flight.size()) < window && submitted < total) {
        bus::DesignRequest r = NewRequest(plugin, type, payload);
        if (!client_->Submit(r).ok()) return 0;
        in_flight.insert(r.request_id);
        ++submitted;
      }
      auto changed = client_->Poll(100ms);
      if (!changed.ok()) return 0;
      for (const std::string& id : *changed) {
        const bus::RequestProgress* p = client_->Find(id);
        if (!p || !p->complete() || !in_flight.count(id)) continue;
        if (p->status->state != bus::DesignState::kDone) ++failed;
        client_->Forget(id);
        in_flight.erase(id);
        ++completed;
      }
      if (Clock::now() - t0 > 300s) break;
    }
    if (failed > 0)
      std::fprintf(stderr, "%s: %d of %d failed\n", plugin.c_str(), failed, completed);
    return completed / std::chrono::duration<double>(Clock::now() - t0).count() * 60.0;
  }

  bus::DesignRequest NewRequest(const std::string& plugin, const std::string& type,
                                const std::string& payload) {
    bus::DesignRequest r;
    r.request_id = "bench-" + std::to_string(getpid()) + "-" + std::to_string(next_id_++);
    r.client_id = client_->client_id();
    r.plugin = plugin;
    r.payload_type = type;
    r.payload = payload;
    return r;
  }

  int Fail(const Status& st) {
    std::fprintf(stderr, "bus_bench: %s\n", st.ToString().c_str());
    return 1;
  }

  bool quick_;
  DomainLease server_domain_;
  DomainLease ddsperf_domain_;
  TempDir dir_;
  std::unique_ptr<bus::DesignClient> client_;
  int64_t next_id_ = 0;
};

}  // namespace
}  // namespace servotune::testing

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  return servotune::testing::Bench(quick).Run();
}
