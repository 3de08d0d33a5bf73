#include "cogmap/viz/server.h"

#include <cogmap/eval/json.h>
#include <cogmap/transport/process.h>
#include <httplib.h>

#include "cogmap/viz/page.h"
#include "cogmap/viz/panels.h"

namespace cogmap::viz {
namespace {

using Clock = std::chrono::steady_clock;

double Age(Clock::time_point t, Clock::time_point now) {
  return t == Clock::time_point{} ? -1.0 : std::chrono::duration<double>(now - t).count();
}

// JSON has no NaN/Inf: eval::DumpJson writes them as null.
template <typename T>
eval::Json TopicJson(const Latest<T>& l, Clock::time_point now) {
  return {{"frame", l.sample ? static_cast<long long>(l.sample->header().frame_seq()) : -1},
          {"updates", l.updates},
          {"gaps", l.gaps},
          {"age_s", Age(l.at, now)}};
}

void Readouts(const Snapshot& s, int top_units, eval::Json* j) {
  eval::Json& out = *j;
  out["odometry"] = nullptr;
  if (const auto* o = s.odometry.sample.get()) {
    out["odometry"] = {{"v", o->v()},
                       {"omega", o->omega()},
                       {"status", int(o->status())},
                       {"quality", o->quality()},
                       {"oracle", o->oracle()}};
  }
  out["view"] = nullptr;
  if (const auto* v = s.view.sample.get()) {
    out["view"] = {{"view_id", v->view_id()},
                   {"novel", v->novel()},
                   {"score", v->score()},
                   {"valid", v->valid()}};
  }
  out["hd"] = nullptr;
  if (const auto* h = s.hd.sample.get()) {
    out["hd"] = {{"heading", h->heading()}, {"omega", h->omega()}, {"calibrated", h->calibrated()}};
  }
  eval::Json grid = eval::Json::array();
  for (const auto& latest : s.grid) {
    const auto* g = latest.sample.get();
    if (!g) {
      grid.push_back(nullptr);
      continue;
    }
    const auto peak = PeakVelocitySlice(*g);
    grid.push_back({{"phase_x", g->phase_x()},
                    {"phase_y", g->phase_y()},
                    {"calibrated", g->calibrated()},
                    {"peak_slice", {peak.first, peak.second}}});
  }
  out["grid"] = std::move(grid);
  out["place"] = nullptr;
  if (const auto* p = s.place.sample.get()) {
    eval::Json top = eval::Json::array();
    for (const auto& [unit, rate] : TopUnits(*p, top_units)) top.push_back({unit, rate});
    out["place"] = {{"active", p->ids().size()},
                    {"sparsity", p->sparsity()},
                    {"impl", p->impl()},
                    {"top", std::move(top)}};
  }
  out["bvc"] = nullptr;
  if (const auto* b = s.bvc.sample.get()) {
    out["bvc"] = {{"matched", b->matched()}, {"match_frame", b->match_frame_seq()},
                  {"fitness", b->fitness()}, {"margin", b->margin()},
                  {"tried", b->tried()},     {"n_points", b->n_points()}};
  }
  out["map"] = nullptr;
  if (const auto* m = s.map.sample.get()) {
    out["map"] = {{"vertices", m->vertices().size()},
                  {"links", m->links().size()},
                  {"loops", m->loops().size()},
                  {"current_vertex", m->current_vertex()},
                  {"x", m->x()},
                  {"y", m->y()},
                  {"theta", m->theta()}};
  }
}

}  // namespace

void RateMeter::Tick() {
  const auto now = Clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  times_.push_back(now);
  ++total_;
  Trim(now);
}

void RateMeter::Trim(Clock::time_point now) const {
  while (!times_.empty() && now - times_.front() > window_) times_.pop_front();
}

double RateMeter::PerSecond() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Trim(Clock::now());
  return times_.size() / std::chrono::duration<double>(window_).count();
}

std::uint64_t RateMeter::total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}

const std::vector<std::string>& PanelNames() {
  static const std::vector<std::string> names{"camera", "hd",         "grid0",      "grid1",
                                              "grid2",  "grid0_conj", "grid1_conj", "grid2_conj",
                                              "place",  "map",        "bvc"};
  return names;
}

VizServer::VizServer(const LiveState* state, ServerOptions options)
    : state_(state), options_(std::move(options)), http_(std::make_unique<httplib::Server>()) {
  for (const auto& n : PanelNames()) cache_[n];  // fixed set: the map is never rehashed
  Routes();
}

VizServer::~VizServer() = default;

int VizServer::Bind() {
  if (options_.port == 0) return http_->bind_to_any_port(options_.bind);
  return http_->bind_to_port(options_.bind, options_.port) ? options_.port : -1;
}

void VizServer::Serve() { http_->listen_after_bind(); }
void VizServer::Stop() { http_->stop(); }

std::string VizServer::StateJson() {
  polls_.Tick();
  const Snapshot s = state_->Get();
  const auto now = Clock::now();
  eval::Json j = eval::Json::object();
  j["uptime_s"] = Age(start_, now);
  eval::Json& topics = j["topics"];
  topics["stereo"] = TopicJson(s.stereo, now);
  topics["odometry"] = TopicJson(s.odometry, now);
  topics["view"] = TopicJson(s.view, now);
  topics["hd"] = TopicJson(s.hd, now);
  for (std::size_t m = 0; m < s.grid.size(); ++m) {
    topics["grid" + std::to_string(m)] = TopicJson(s.grid[m], now);
  }
  topics["place"] = TopicJson(s.place, now);
  topics["map"] = TopicJson(s.map, now);
  topics["bvc"] = TopicJson(s.bvc, now);
  topics["done"] = TopicJson(s.done, now);
  Readouts(s, options_.top_units, &j);
  eval::Json& health = j["health"] = eval::Json::object();
  for (const auto& [source, seen] : s.health) {
    const auto& h = seen.health;
    health[source] = {{"state", transport::HealthStateName(h.state())},
                      {"frames_processed", h.frames_processed()},
                      {"last_frame", h.last_frame()},
                      {"frames_dropped", h.frames_dropped()},
                      {"bad_messages", h.bad_messages()},
                      {"step_ms_p50", h.step_ms_p50()},
                      {"step_ms_p99", h.step_ms_p99()},
                      {"age_s", Age(seen.at, now)}};
  }
  j["viewer"] = {{"bad_messages", s.bad_messages}, {"polls_per_s", polls_.PerSecond()}};
  return eval::DumpJson(j, -1) + "\n";
}

std::string VizServer::StatsJson() const {
  eval::Json j = {{"polls_per_s", polls_.PerSecond()},     {"polls", polls_.total()},
                  {"images_per_s", images_.PerSecond()},   {"images", images_.total()},
                  {"renders_per_s", renders_.PerSecond()}, {"renders", renders_.total()}};
  std::lock_guard<std::mutex> lock(report_mutex_);
  j["client_age_s"] = Age(report_at_, Clock::now());
  j["client"] = report_;
  return eval::DumpJson(j, -1) + "\n";
}

bool VizServer::SetClientReport(const std::string& json) {
  eval::Json report = eval::Json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!report.is_object()) return false;
  std::lock_guard<std::mutex> lock(report_mutex_);
  report_ = std::move(report);
  report_at_ = Clock::now();
  return true;
}

std::optional<std::shared_ptr<const std::vector<unsigned char>>> VizServer::Panel(
    const std::string& name) {
  auto it = cache_.find(name);
  if (it == cache_.end()) return std::nullopt;
  const Snapshot s = state_->Get();
  std::uint64_t version = 0;
  std::function<cv::Mat()> draw;
  if (name == "camera" && s.stereo.sample) {
    version = s.stereo.updates;
    draw = [&] { return CameraPanel(*s.stereo.sample); };
  } else if (name == "hd" && s.hd.sample) {
    version = s.hd.updates;
    draw = [&] { return HdPanel(*s.hd.sample); };
  } else if (name == "place" && s.place.sample) {
    version = s.place.updates;
    draw = [&] { return PlacePanel(*s.place.sample, options_.top_units); };
  } else if (name == "bvc" && s.bvc.sample) {
    version = s.bvc.updates;
    draw = [&] { return BvcPanel(*s.bvc.sample); };
  } else if (name == "map" && s.map.sample) {
    version = s.map.updates;
    draw = [&] { return MapPanel(*s.map.sample); };
  } else if (name.rfind("grid", 0) == 0) {
    const auto& g = s.grid[name[4] - '0'];  // names are fixed: grid0..2[_conj]
    if (g.sample) {
      version = g.updates;
      const bool conj = name.size() > 5;
      draw = [&g, conj] {
        return conj ? GridConjunctivePanel(*g.sample) : GridSheetPanel(*g.sample);
      };
    }
  }
  if (!draw) return std::nullopt;
  Cached& c = it->second;
  std::lock_guard<std::mutex> lock(c.mutex);
  if (!c.image || c.version != version) {
    const cv::Mat img = draw();
    c.image = std::make_shared<const std::vector<unsigned char>>(name == "camera" ? EncodeJpeg(img)
                                                                                  : EncodePng(img));
    c.version = version;
    renders_.Tick();
  }
  images_.Tick();
  return c.image;
}

void VizServer::Routes() {
  auto& h = *http_;
  // A stalled client only ever occupies one of these threads, never a DDS thread.
  h.new_task_queue = [] { return new httplib::ThreadPool(16); };
  h.set_read_timeout(5);
  h.set_write_timeout(5);
  h.set_payload_max_length(64 * 1024);
  h.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(kPage, "text/html; charset=utf-8");
  });
  h.Get("/api/state", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(StateJson(), "application/json");
  });
  h.Get("/api/stats", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(StatsJson(), "application/json");
  });
  h.Post("/api/report", [this](const httplib::Request& req, httplib::Response& res) {
    // Kept for /api/stats: only a JSON object.
    if (!SetClientReport(req.body)) {
      res.status = 400;
      return;
    }
    res.set_content("{}", "application/json");
  });
  // /panel/<name>: PNG, except the camera (JPEG).
  h.Get(R"(/panel/(\w+))", [this](const httplib::Request& req, httplib::Response& res) {
    const auto png = Panel(req.matches[1]);
    if (!png) {
      res.status = 404;
      res.set_content("no data yet", "text/plain");
      return;
    }
    const auto& bytes = **png;
    res.set_header("Cache-Control", "no-store");
    res.set_content(reinterpret_cast<const char*>(bytes.data()), bytes.size(),
                    req.matches[1] == "camera" ? "image/jpeg" : "image/png");
  });
}

}  // namespace cogmap::viz
