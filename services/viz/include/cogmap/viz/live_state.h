#pragma once
// The latest sample of every neural-state topic, as a viewer sees it. The DDS threads only swap a
// pointer under a short lock; all drawing happens later on the HTTP threads, so a slow viewer
// never holds up a listener, and the listener never holds up a writer (see Subscribe()).
#include <cogmap.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace cogmap::transport {
class Node;
}

namespace cogmap::viz {

// One topic (or one grid module) as last seen.
template <typename T>
struct Latest {
  std::shared_ptr<const T> sample;
  std::uint64_t updates = 0;  ///< samples received so far (also the cache key of its panel)
  std::uint64_t gaps = 0;     ///< frames skipped between consecutive samples (viewer-side loss)
  std::chrono::steady_clock::time_point at{};
};

struct HealthSeen {
  msg::Health health;
  std::chrono::steady_clock::time_point at{};
};

// A consistent copy of everything (shared pointers: cheap to take under the lock).
struct Snapshot {
  Latest<msg::StereoFrame> stereo;
  Latest<msg::Odometry> odometry;
  Latest<msg::ViewActivation> view;
  Latest<msg::HdState> hd;
  std::array<Latest<msg::GridState>, 3> grid;
  Latest<msg::PlaceCode> place;
  Latest<msg::MapUpdate> map;
  Latest<msg::BvcActivation> bvc;  ///< the last activation that stored a code (every few m)
  Latest<msg::FrameDone> done;
  std::map<std::string, HealthSeen> health;
  std::uint64_t bad_messages = 0;  ///< samples the viewer could not place (e.g. module > 2)
};

class LiveState {
 public:
  void Put(std::shared_ptr<const msg::StereoFrame> s) { Store(&state_.stereo, std::move(s)); }
  void Put(std::shared_ptr<const msg::Odometry> s) { Store(&state_.odometry, std::move(s)); }
  void Put(std::shared_ptr<const msg::ViewActivation> s) { Store(&state_.view, std::move(s)); }
  void Put(std::shared_ptr<const msg::HdState> s) { Store(&state_.hd, std::move(s)); }
  void Put(std::shared_ptr<const msg::GridState> s);
  void Put(std::shared_ptr<const msg::PlaceCode> s) { Store(&state_.place, std::move(s)); }
  void Put(std::shared_ptr<const msg::MapUpdate> s) { Store(&state_.map, std::move(s), false); }
  void Put(std::shared_ptr<const msg::FrameDone> s) { Store(&state_.done, std::move(s)); }
  void Put(std::shared_ptr<const msg::BvcActivation> s) {
    if (!s->code().empty()) Store(&state_.bvc, std::move(s), false);
  }
  void Put(std::shared_ptr<const msg::Health> s);

  Snapshot Get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return state_;
  }

 private:
  // per_frame: the topic carries every frame, so a jump in frame_seq is a sample we missed.
  template <typename T>
  void Store(Latest<T>* slot, std::shared_ptr<const T> s, bool per_frame = true) {
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t seq = s->header().frame_seq();
    if (per_frame && slot->sample && seq > slot->sample->header().frame_seq() + 1)
      slot->gaps += seq - slot->sample->header().frame_seq() - 1;
    slot->sample = std::move(s);
    ++slot->updates;
    slot->at = now;
  }

  mutable std::mutex mutex_;
  Snapshot state_;
};

// Subscribes `state` to every topic of docs/architecture.md §2 except Control, with reader QoS set
// here in code (not from profiles.xml): BEST_EFFORT, VOLATILE, KEEP_LAST with a small depth. A
// best-effort reader never acknowledges, so a RELIABLE writer never keeps a sample or waits for
// it: the viewer cannot back-pressure the lockstep pipeline. Deletes its readers before their
// listeners go away; destroy it before the node.
class Subscription {
 public:
  Subscription(transport::Node* node, LiveState* state);
  ~Subscription();
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cogmap::viz
