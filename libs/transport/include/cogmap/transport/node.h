#pragma once
// A DDS participant for one process, with typed writers and readers whose QoS come from the
// named profiles in deploy/dds/profiles.xml. The only place (with idl/ and services/) that
// knows Fast DDS.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cogmap/transport/topics.h"

namespace cogmap::transport {

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Path of the profiles file: $FASTRTPS_DEFAULT_PROFILES_FILE, else deploy/dds/profiles.xml
// found next to the executable's source tree, else none (Fast DDS defaults).
std::string ProfilesFile();

// Shared memory is used only where tmpfs can back every segment of two whole pipelines on one
// machine (a default container's 64 MB /dev/shm cannot: Fast DDS would die of SIGBUS); else the
// participant falls back to UDP on loopback, with a one-line warning. COGMAP_SHM=off|on forces.
inline constexpr std::uint64_t kShmSegmentsPerMachine = 24;
struct ShmSpace {
  std::uint64_t total_bytes = 0;
  std::uint64_t free_bytes = 0;
};
bool ShmFits(const ShmSpace& space, std::uint64_t segment_bytes);
std::optional<ShmSpace> MeasureShm(const std::string& dir);

template <typename T>
class Writer {
 public:
  explicit Writer(eprosima::fastdds::dds::DataWriter* w) : writer_(w) {}
  bool Write(const T& sample) { return writer_->write(const_cast<T*>(&sample)); }
  int Matched() const;
  // Waits until at least n readers are matched; false on timeout.
  bool WaitForMatched(int n, std::chrono::milliseconds timeout) const;
  // Waits until every matched reliable reader has acknowledged every sample written; false on
  // timeout. Before a writer goes away: a sample lost on the wire is repaired only while its
  // writer lives.
  bool WaitForAcknowledged(std::chrono::milliseconds timeout) const;

 private:
  eprosima::fastdds::dds::DataWriter* writer_;
};

// Queues the received samples, at most the reader's history depth (its QoS profile) per
// matched writer, as KEEP_LAST would: when full the oldest goes (counted, warned once). Per
// writer, because a reader that joins late (a swapped region) gets every writer's
// transient-local history at once: the three grid modules' GridStates into one dg. Take() pops in
// arrival order and wakes on data: the listener notifies a condition variable, nothing polls.
template <typename T>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  bool Take(T* out, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return !queue_.empty(); })) return false;
    *out = std::move(queue_.front().sample);
    Forget(queue_.front().writer);
    queue_.pop_front();
    return true;
  }
  std::size_t Pending() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.size();
  }
  int Matched() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return matched_;
  }
  // Samples dropped because the queue held its depth already (the consumer fell behind).
  std::uint64_t Dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  // Payloads that could not be decoded (not CDR, truncated): dropped, warned once.
  std::uint64_t Undecodable() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return undecodable_;
  }
  // Called (from the DDS thread) after each queued sample; set before samples can arrive.
  void SetNotify(std::function<void()> notify) { notify_ = std::move(notify); }
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    const auto depth = static_cast<std::size_t>(std::max(1, reader->get_qos().history().depth));
    eprosima::fastdds::dds::SampleInfo info;
    while (true) {
      T sample;  // deserialised here once, then moved (a stereo frame is ~1 MB)
      ClearUndecodable();
      if (reader->take_next_sample(&sample, &info) != ReturnCode_t::RETCODE_OK) break;
      if (!info.valid_data) continue;
      if (WasUndecodable()) {
        NoteUndecodable(reader);
        continue;
      }
      bool first_drop = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        // Only the writer's own oldest sample goes: a writer that floods the topic cannot push
        // another writer's samples out (a FrameDone flood cost the player the real FrameDone).
        if (queued_of_[info.publication_handle] >= depth) {
          DropOldestOf(info.publication_handle);
          first_drop = dropped_++ == 0;
        }
        ++queued_of_[info.publication_handle];
        queue_.push_back({info.publication_handle, std::move(sample)});
      }
      if (first_drop) WarnFull(reader, depth);
      cv_.notify_one();
      if (notify_) notify_();
    }
  }
  void on_subscription_matched(
      eprosima::fastdds::dds::DataReader*,
      const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
    std::lock_guard<std::mutex> lock(mutex_);
    matched_ = s.current_count;
  }

 private:
  // A BEST_EFFORT topic (Health) accepts losing samples by its QoS: only reliable ones warn.
  static void WarnFull(eprosima::fastdds::dds::DataReader* reader, std::size_t depth) {
    if (reader->get_qos().reliability().kind != eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS) {
      return;
    }
    std::cerr << "warning: reader of " << reader->get_topicdescription()->get_name() << " fell "
              << depth << " samples behind (its history depth): dropping the oldest\n";
  }
  void NoteUndecodable(eprosima::fastdds::dds::DataReader* reader) {
    std::uint64_t n = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      n = ++undecodable_;
    }
    if (n == 1) {
      std::cerr << "warning: reader of " << reader->get_topicdescription()->get_name()
                << " got a payload it cannot decode (not CDR, or truncated): dropped\n";
    }
  }
  struct Queued {
    eprosima::fastrtps::rtps::InstanceHandle_t writer;
    T sample;
  };
  void Forget(const eprosima::fastrtps::rtps::InstanceHandle_t& writer) {
    const auto it = queued_of_.find(writer);
    if (it != queued_of_.end() && --it->second == 0) queued_of_.erase(it);
  }
  void DropOldestOf(const eprosima::fastrtps::rtps::InstanceHandle_t& writer) {
    const auto it = std::find_if(queue_.begin(), queue_.end(),
                                 [&](const Queued& q) { return q.writer == writer; });
    if (it == queue_.end()) return;
    Forget(writer);
    queue_.erase(it);
  }
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Queued> queue_;
  std::map<eprosima::fastrtps::rtps::InstanceHandle_t, std::size_t> queued_of_;  // per writer
  std::uint64_t dropped_ = 0;
  std::uint64_t undecodable_ = 0;
  int matched_ = 0;
  std::function<void()> notify_;
};

// Runs that share a domain never mix: `cogmap run` sets $COGMAP_RUN (a fresh id) for itself and
// every process it starts, and their publishers and subscribers use the DDS partition
// "cogmap-run-<id>", which another run's endpoints never match. Unset (a region started by hand
// or by compose), the default partition. An observer (`cogmap echo`, the viewer) subscribes to
// "*" and "" instead (every run, and the default partition, which "*" does not match in Fast DDS
// 2.9), unless $COGMAP_RUN names one run.
inline constexpr char kRunEnv[] = "COGMAP_RUN";
enum class Scope { kOwnRun, kEveryRun };
// The partition of $COGMAP_RUN, "" when it is unset or empty.
std::string RunPartition();

// The remote participants a node has discovered, by name (with DDS Security: only those that
// authenticated), so that a match that never forms can be blamed on a participant pair.
class PeerWatch : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void onParticipantAuthentication(
      eprosima::fastdds::dds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override;
  // Sorted names of the participants discovered and not gone; under DDS Security those whose
  // handshake has not completed are marked "(not authenticated)" (Fast DDS 2.9 reports a
  // participant as discovered before its authentication).
  std::vector<std::string> Peers() const;

 private:
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GUID_t, std::string> names_;
  std::set<eprosima::fastrtps::rtps::GUID_t> authenticated_;
  bool secured_ = false;  // an authentication was reported
};

class Node {
 public:
  // Loads the XML profiles first (or the default QoS would silently ignore them).
  // `listener` (may be null) must outlive the node.
  Node(int domain_id, const std::string& name,
       eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr,
       Scope scope = Scope::kOwnRun);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  template <typename T>
  Writer<T> CreateWriter();
  // The returned reader lives as long as the node.
  template <typename T>
  Reader<T>* CreateReader();
  const std::string& name() const { return name_; }
  eprosima::fastdds::dds::DomainParticipant* participant() { return participant_; }
  // The subscriber this node reads through (its QoS holds the run's partitions).
  eprosima::fastdds::dds::Subscriber* subscriber() { return subscriber_; }
  // The participants this node discovered (empty when the caller gave its own listener).
  std::vector<std::string> Peers() const { return watch_.Peers(); }

 private:
  eprosima::fastdds::dds::Topic* GetTopic(const std::string& name,
                                          eprosima::fastdds::dds::TopicDataType* type);
  std::string name_;
  PeerWatch watch_;  // declared before the participant: it must outlive it
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::vector<std::shared_ptr<eprosima::fastdds::dds::DataReaderListener>> listeners_;
};

// ---- templates ----
template <typename T>
int Writer<T>::Matched() const {
  eprosima::fastdds::dds::PublicationMatchedStatus s;
  writer_->get_publication_matched_status(s);
  return s.current_count;
}

template <typename T>
bool Writer<T>::WaitForMatched(int n, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (Matched() < n) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

template <typename T>
bool Writer<T>::WaitForAcknowledged(std::chrono::milliseconds timeout) const {
  const auto ms = timeout.count();
  const eprosima::fastrtps::Duration_t wait(static_cast<std::int32_t>(ms / 1000),
                                            static_cast<std::uint32_t>(ms % 1000) * 1000000u);
  return writer_->wait_for_acknowledgments(wait) == ReturnCode_t::RETCODE_OK;
}

template <typename T>
Writer<T> Node::CreateWriter() {
  using Traits = Topic<T>;
  auto* topic = GetTopic(Traits::kName, new typename Traits::PubSub());
  auto* w = publisher_->create_datawriter_with_profile(topic, Traits::kWriterProfile);
  if (!w) throw TransportError(std::string("cannot create writer for ") + Traits::kName);
  return Writer<T>(w);
}

template <typename T>
Reader<T>* Node::CreateReader() {
  using Traits = Topic<T>;
  auto* topic = GetTopic(Traits::kName, new typename Traits::PubSub());
  auto listener = std::make_shared<Reader<T>>();
  auto* r =
      subscriber_->create_datareader_with_profile(topic, Traits::kReaderProfile, listener.get());
  if (!r) throw TransportError(std::string("cannot create reader for ") + Traits::kName);
  listeners_.push_back(listener);
  return listener.get();
}

}  // namespace cogmap::transport
