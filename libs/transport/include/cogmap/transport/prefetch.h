#pragma once
// Produces items first..last-1 in order on its own thread, at most `depth` ahead of the
// consumer: the player decodes frame k+1.. while frame k is in the pipeline, so decoding is off
// the critical path. No middleware: tested on its own.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>

namespace cogmap::transport {

template <typename T>
class Prefetcher {
 public:
  using ProduceFn = std::function<T(std::uint64_t index)>;

  // Starts producing at once. An exception thrown by produce(k) is rethrown by the Next() that
  // would have returned item k; nothing after k is produced.
  Prefetcher(std::uint64_t first, std::uint64_t last, std::size_t depth, ProduceFn produce)
      : next_(first), last_(last), depth_(depth < 1 ? 1 : depth), produce_(std::move(produce)) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~Prefetcher() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  Prefetcher(const Prefetcher&) = delete;
  Prefetcher& operator=(const Prefetcher&) = delete;

  // The next item in index order; blocks until it is produced. Call at most last - first times.
  T Next() {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return !ready_.empty() || error_; });
    if (ready_.empty()) std::rethrow_exception(error_);
    T item = std::move(ready_.front());
    ready_.pop_front();
    lock.unlock();
    cv_.notify_all();
    return item;
  }

 private:
  void Loop() {
    for (std::uint64_t k = next_; k < last_; ++k) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return stop_ || ready_.size() < depth_; });
        if (stop_) return;
      }
      try {
        T item = produce_(k);
        std::lock_guard<std::mutex> lock(mutex_);
        ready_.push_back(std::move(item));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
      }
      cv_.notify_all();
      if (error_) return;  // written only by this thread
    }
  }

  std::uint64_t next_, last_;
  std::size_t depth_;
  ProduceFn produce_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<T> ready_;
  std::exception_ptr error_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace cogmap::transport
