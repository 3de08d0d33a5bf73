#pragma once
// The viewer's HTTP side: the page, /api/state (JSON of what arrived), /panel/<name> (drawn
// on request from the latest sample, cached per sample), /api/report (the page posts what it
// shows and its own update rate) and /api/stats (server-side request rates + that report).
#include <cogmap/eval/json.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cogmap/viz/live_state.h"

namespace httplib {
class Server;
}

namespace cogmap::viz {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;  ///< 0: any free port
  int top_units = 5;
};

// Counts events over a sliding window of wall-clock time.
class RateMeter {
 public:
  explicit RateMeter(std::chrono::milliseconds window = std::chrono::seconds(2))
      : window_(window) {}
  void Tick();
  double PerSecond() const;
  std::uint64_t total() const;

 private:
  void Trim(std::chrono::steady_clock::time_point now) const;
  std::chrono::milliseconds window_;
  mutable std::mutex mutex_;
  mutable std::deque<std::chrono::steady_clock::time_point> times_;
  std::uint64_t total_ = 0;
};

// Panel names: camera, hd, grid0..2, grid0_conj..grid2_conj, place, map, bvc.
const std::vector<std::string>& PanelNames();

class VizServer {
 public:
  VizServer(const LiveState* state, ServerOptions options);
  ~VizServer();
  VizServer(const VizServer&) = delete;
  VizServer& operator=(const VizServer&) = delete;

  // Binds; returns the port (useful with port 0) or -1 if the address is taken/invalid.
  int Bind();
  // Serves until Stop() (blocking).
  void Serve();
  void Stop();

  std::string StateJson();
  std::string StatsJson() const;
  // The panel's image (PNG; the camera JPEG) from the latest sample; nullopt for an unknown name
  // or no data yet.
  std::optional<std::shared_ptr<const std::vector<unsigned char>>> Panel(const std::string& name);
  // The page's report for /api/stats; false (and ignored) unless it is a JSON object.
  bool SetClientReport(const std::string& json);

 private:
  struct Cached {
    std::uint64_t version = 0;
    std::shared_ptr<const std::vector<unsigned char>> image;
    std::mutex mutex;  ///< one render per panel at a time
  };
  void Routes();

  const LiveState* state_;
  ServerOptions options_;
  std::unique_ptr<httplib::Server> http_;
  std::map<std::string, Cached> cache_;
  RateMeter polls_, images_, renders_;
  mutable std::mutex report_mutex_;
  eval::Json report_;  ///< null until the page reports
  std::chrono::steady_clock::time_point report_at_{};
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace cogmap::viz
