// Typed topics, readers and writers over the Cyclone DDS C API, and the waitset that wakes a thread
// when data arrives. Each owns its entity (entity.h); each dds_ call's return code becomes a
// Status.
#pragma once

#include <dds/dds.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "servotune/bus/dds_status.h"
#include "servotune/bus/entity.h"
#include "servotune/bus/participant.h"
#include "servotune/bus/topics.h"

namespace servotune::bus {

template <typename Message>
class Topic {
 public:
  using Traits = TopicTraits<Message>;

  static StatusOr<Topic> Create(const Participant& participant) {
    Qos qos = Traits::NewQos();
    const dds_entity_t t = dds_create_topic(participant.get(), Traits::descriptor(), Traits::kName,
                                            qos.get(), nullptr);
    if (t < 0) return DdsStatus(t, "dds_create_topic", Traits::kName);
    Topic topic;
    topic.entity_ = Entity(t);
    return topic;
  }
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

template <typename Message>
class Writer {
 public:
  using Traits = TopicTraits<Message>;

  static StatusOr<Writer> Create(const Participant& participant, const Topic<Message>& topic) {
    Qos qos = Traits::NewQos();
    const dds_entity_t w = dds_create_writer(participant.get(), topic.get(), qos.get(), nullptr);
    if (w < 0) return DdsStatus(w, "dds_create_writer", Traits::kName);
    Writer writer;
    writer.entity_ = Entity(w);
    return writer;
  }

  Status Write(const Message& m) const {
    typename Traits::Borrowed b;
    Traits::Borrow(m, &b);
    return DdsStatus(dds_write(entity_.get(), &b.sample), "dds_write", Traits::kName);
  }

  // Drops the instance `key` (a message whose key fields are set) from the writer and its durable
  // history; readers see it disposed.
  Status Unregister(const Message& key) const {
    typename Traits::Borrowed b;
    Traits::Borrow(key, &b);
    const dds_return_t rc = dds_unregister_instance(entity_.get(), &b.sample);
    // An instance never written (or already gone) is not an error for the caller.
    if (rc == DDS_RETCODE_PRECONDITION_NOT_MET || rc == DDS_RETCODE_BAD_PARAMETER) {
      return Status::Ok();
    }
    return DdsStatus(rc, "dds_unregister_instance", Traits::kName);
  }

  StatusOr<uint32_t> MatchedReaders() const {
    dds_publication_matched_status_t s;
    const dds_return_t rc = dds_get_publication_matched_status(entity_.get(), &s);
    if (rc < 0) return DdsStatus(rc, "dds_get_publication_matched_status", Traits::kName);
    return s.current_count;
  }

  // Blocks until every matched reader acknowledged what was written (or the timeout passes).
  Status WaitForAcks(std::chrono::nanoseconds timeout) const {
    return DdsStatus(dds_wait_for_acks(entity_.get(), timeout.count()), "dds_wait_for_acks",
                     Traits::kName);
  }

  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

template <typename Message>
class Reader {
 public:
  using Traits = TopicTraits<Message>;

  static StatusOr<Reader> Create(const Participant& participant, const Topic<Message>& topic) {
    Qos qos = Traits::NewQos();
    const dds_entity_t r = dds_create_reader(participant.get(), topic.get(), qos.get(), nullptr);
    if (r < 0) return DdsStatus(r, "dds_create_reader", Traits::kName);
    Reader reader;
    reader.entity_ = Entity(r);
    // Triggers while the reader holds any sample: what a waitset waits on.
    const dds_entity_t c = dds_create_readcondition(r, DDS_ANY_STATE);
    if (c < 0) return DdsStatus(c, "dds_create_readcondition", Traits::kName);
    reader.condition_ = c;
    return reader;
  }

  // Takes up to kBatch samples (fewer when fewer are there), copying them out of the reader's loan.
  StatusOr<std::vector<Received<Message>>> Take() const {
    constexpr int kBatch = 64;
    std::array<void*, kBatch> samples{};
    std::array<dds_sample_info_t, kBatch> infos;
    const dds_return_t n = dds_take(entity_.get(), samples.data(), infos.data(), kBatch, kBatch);
    if (n < 0) return DdsStatus(n, "dds_take", Traits::kName);
    std::vector<Received<Message>> out(static_cast<size_t>(n));
    const int64_t now = NowUnixMs();
    for (dds_return_t i = 0; i < n; ++i) {
      // Key fields are set even in an invalid sample (an instance state change).
      Traits::Copy(*static_cast<const typename Traits::Sample*>(samples[i]), &out[i].message);
      out[i].info.valid_data = infos[i].valid_data;
      out[i].info.instance_alive = infos[i].instance_state == DDS_IST_ALIVE;
      out[i].info.source_unix_ms = infos[i].source_timestamp / DDS_NSECS_IN_MSEC;
      out[i].info.reception_unix_ms = now;
      out[i].info.writer = infos[i].publication_handle;
    }
    if (n > 0) {
      const dds_return_t rc = dds_return_loan(entity_.get(), samples.data(), n);
      if (rc < 0) return DdsStatus(rc, "dds_return_loan", Traits::kName);
    }
    return out;
  }

  StatusOr<uint32_t> MatchedWriters() const {
    dds_subscription_matched_status_t s;
    const dds_return_t rc = dds_get_subscription_matched_status(entity_.get(), &s);
    if (rc < 0) return DdsStatus(rc, "dds_get_subscription_matched_status", Traits::kName);
    return s.current_count;
  }

  dds_entity_t get() const { return entity_.get(); }
  dds_entity_t condition() const { return condition_; }  // owned by the reader

 private:
  Entity entity_;
  dds_entity_t condition_ = 0;
};

// Wakes a thread blocked in WaitSet::Wait from another thread (shutdown, new work).
class GuardCondition {
 public:
  static StatusOr<GuardCondition> Create(const Participant& participant) {
    const dds_entity_t g = dds_create_guardcondition(participant.get());
    if (g < 0) return DdsStatus(g, "dds_create_guardcondition");
    GuardCondition guard;
    guard.entity_ = Entity(g);
    return guard;
  }
  Status Trigger() const {
    return DdsStatus(dds_set_guardcondition(entity_.get(), true), "dds_set_guardcondition");
  }
  Status Clear() const {
    return DdsStatus(dds_set_guardcondition(entity_.get(), false), "dds_set_guardcondition");
  }
  dds_entity_t get() const { return entity_.get(); }

 private:
  Entity entity_;
};

class WaitSet {
 public:
  static StatusOr<WaitSet> Create(const Participant& participant) {
    const dds_entity_t w = dds_create_waitset(participant.get());
    if (w < 0) return DdsStatus(w, "dds_create_waitset");
    WaitSet waitset;
    waitset.entity_ = Entity(w);
    return waitset;
  }

  // `token` comes back from Wait when `condition` triggered.
  Status Attach(dds_entity_t condition, dds_attach_t token) const {
    return DdsStatus(dds_waitset_attach(entity_.get(), condition, token), "dds_waitset_attach");
  }

  // The tokens of the conditions that triggered; empty after the timeout.
  StatusOr<std::vector<dds_attach_t>> Wait(std::chrono::nanoseconds timeout) const {
    std::array<dds_attach_t, 16> triggered{};
    const dds_return_t n = dds_waitset_wait(entity_.get(), triggered.data(), triggered.size(),
                                            std::max<int64_t>(0, timeout.count()));
    if (n < 0) return DdsStatus(n, "dds_waitset_wait");
    return std::vector<dds_attach_t>(triggered.begin(),
                                     triggered.begin() + std::min<size_t>(n, triggered.size()));
  }

 private:
  Entity entity_;
};

}  // namespace servotune::bus
