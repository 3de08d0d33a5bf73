#pragma once
// Joins a region's inputs by frame_seq (never by arrival time) and releases complete sets
// strictly in frame order. No middleware: tested on its own.
#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>

namespace cogmap::transport {

// Stores v in slot unless it is already filled (a duplicate: returns false).
template <typename T>
bool PutOnce(std::optional<T>& slot, T v) {
  if (slot.has_value()) return false;
  slot = std::move(v);
  return true;
}

struct JoinCounters {
  std::uint64_t late = 0;        ///< sample for a frame already released or skipped
  std::uint64_t duplicates = 0;  ///< second sample for the same input of a frame
  std::uint64_t dropped = 0;     ///< incomplete frames given up (buffer full or skipped)
};

// Set: a struct of std::optional inputs with `bool Complete() const`.
template <typename Set>
class FrameJoiner {
 public:
  explicit FrameJoiner(std::size_t capacity = 64) : capacity_(capacity) {}

  // The pending set of frame `seq`, or nullptr for a late sample (counted).
  Set* Slot(std::uint64_t seq) {
    if (next_ && seq < *next_) {
      ++counters_.late;
      return nullptr;
    }
    if (auto it = pending_.find(seq); it != pending_.end()) return &it->second;
    if (pending_.size() >= capacity_ && seq < pending_.begin()->first) {
      // Older than every pending frame of a full buffer: it would be the one evicted (handing
      // it the slot just erased was a use-after-free).
      ++counters_.dropped;
      next_ = pending_.begin()->first;
      return nullptr;
    }
    while (pending_.size() >= capacity_) {  // evict the oldest incomplete frame
      pending_.erase(pending_.begin());
      ++counters_.dropped;
      next_ = pending_.empty() ? seq : std::min(seq, pending_.begin()->first);
    }
    return &pending_[seq];
  }
  void CountDuplicate() { ++counters_.duplicates; }

  // Next complete set in frame order. In lockstep (skip = false) only the expected frame is
  // released; free-running (skip = true) may skip older incomplete frames (counted dropped).
  std::optional<std::pair<std::uint64_t, Set>> PopReady(bool skip) {
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (!it->second.Complete()) {
        if (!skip && (!next_ || it->first == *next_)) return std::nullopt;
        continue;
      }
      if (!skip && next_ && it->first != *next_) return std::nullopt;
      const std::uint64_t seq = it->first;
      const auto older = std::distance(pending_.begin(), it);
      counters_.dropped += static_cast<std::uint64_t>(older);
      std::pair<std::uint64_t, Set> out{seq, std::move(it->second)};
      pending_.erase(pending_.begin(), std::next(it));
      next_ = seq + 1;
      return out;
    }
    return std::nullopt;
  }
  // Frames before seq are considered done (resume from a checkpoint).
  void SetNext(std::uint64_t seq) {
    next_ = seq;
    pending_.erase(pending_.begin(), pending_.lower_bound(seq));
  }
  std::optional<std::uint64_t> next() const { return next_; }
  const JoinCounters& counters() const { return counters_; }
  std::size_t pending() const { return pending_.size(); }
  std::size_t capacity() const { return capacity_; }

 private:
  std::size_t capacity_;
  std::map<std::uint64_t, Set> pending_;
  std::optional<std::uint64_t> next_;
  JoinCounters counters_;
};

}  // namespace cogmap::transport
