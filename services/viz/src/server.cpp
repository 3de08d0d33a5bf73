#include "cogmap/viz/server.h"

#include <httplib.h>

#include <cmath>
#include <iomanip>
#include <sstream>

#include "cogmap/viz/page.h"
#include "cogmap/viz/panels.h"

namespace cogmap::viz {
namespace {

using Clock = std::chrono::steady_clock;

double Age(Clock::time_point t, Clock::time_point now) {
  return t == Clock::time_point{} ? -1.0 : std::chrono::duration<double>(now - t).count();
}

std::string Escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

// JSON has no NaN/Inf.
std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return os.str();
}

template <typename T>
std::string TopicJson(const Latest<T>& l, Clock::time_point now) {
  std::ostringstream os;
  os << "{\"frame\": " << (l.sample ? static_cast<long long>(l.sample->header().frame_seq()) : -1)
     << ", \"updates\": " << l.updates << ", \"gaps\": " << l.gaps
     << ", \"age_s\": " << Num(Age(l.at, now)) << "}";
  return os.str();
}

std::string Bool(bool b) { return b ? "true" : "false"; }

void Readouts(const Snapshot& s, int top_units, std::ostringstream& os) {
  os << ",\n \"odometry\": ";
  if (const auto* o = s.odometry.sample.get()) {
    os << "{\"v\": " << Num(o->v()) << ", \"omega\": " << Num(o->omega())
       << ", \"status\": " << int(o->status()) << ", \"quality\": " << Num(o->quality())
       << ", \"oracle\": " << Bool(o->oracle()) << "}";
  } else {
    os << "null";
  }
  os << ",\n \"view\": ";
  if (const auto* v = s.view.sample.get()) {
    os << "{\"view_id\": " << v->view_id() << ", \"novel\": " << Bool(v->novel())
       << ", \"score\": " << Num(v->score()) << ", \"valid\": " << Bool(v->valid()) << "}";
  } else {
    os << "null";
  }
  os << ",\n \"hd\": ";
  if (const auto* h = s.hd.sample.get()) {
    os << "{\"heading\": " << Num(h->heading()) << ", \"omega\": " << Num(h->omega())
       << ", \"calibrated\": " << Bool(h->calibrated()) << "}";
  } else {
    os << "null";
  }
  os << ",\n \"grid\": [";
  for (std::size_t m = 0; m < s.grid.size(); ++m) {
    const auto* g = s.grid[m].sample.get();
    os << (m ? ", " : "");
    if (!g) {
      os << "null";
      continue;
    }
    const auto peak = PeakVelocitySlice(*g);
    os << "{\"phase_x\": " << Num(g->phase_x()) << ", \"phase_y\": " << Num(g->phase_y())
       << ", \"calibrated\": " << Bool(g->calibrated()) << ", \"peak_slice\": [" << peak.first
       << ", " << peak.second << "]}";
  }
  os << "],\n \"place\": ";
  if (const auto* p = s.place.sample.get()) {
    os << "{\"active\": " << p->ids().size() << ", \"sparsity\": " << Num(p->sparsity())
       << ", \"impl\": \"" << Escape(p->impl()) << "\", \"top\": [";
    const auto top = TopUnits(*p, top_units);
    for (std::size_t i = 0; i < top.size(); ++i)
      os << (i ? ", " : "") << "[" << top[i].first << ", " << Num(top[i].second) << "]";
    os << "]}";
  } else {
    os << "null";
  }
  os << ",\n \"map\": ";
  if (const auto* m = s.map.sample.get()) {
    os << "{\"vertices\": " << m->vertices().size() << ", \"links\": " << m->links().size()
       << ", \"loops\": " << m->loops().size() << ", \"current_vertex\": " << m->current_vertex()
       << ", \"x\": " << Num(m->x()) << ", \"y\": " << Num(m->y())
       << ", \"theta\": " << Num(m->theta()) << "}";
  } else {
    os << "null";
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
                                              "place",  "map"};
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
  std::ostringstream os;
  os << "{\"uptime_s\": " << Num(Age(start_, now)) << ",\n \"topics\": {";
  os << "\"stereo\": " << TopicJson(s.stereo, now)
     << ", \"odometry\": " << TopicJson(s.odometry, now) << ", \"view\": " << TopicJson(s.view, now)
     << ", \"hd\": " << TopicJson(s.hd, now);
  for (std::size_t m = 0; m < s.grid.size(); ++m)
    os << ", \"grid" << m << "\": " << TopicJson(s.grid[m], now);
  os << ", \"place\": " << TopicJson(s.place, now) << ", \"map\": " << TopicJson(s.map, now)
     << ", \"done\": " << TopicJson(s.done, now) << "}";
  Readouts(s, options_.top_units, os);
  os << ",\n \"health\": {";
  bool first = true;
  for (const auto& [source, seen] : s.health) {
    const auto& h = seen.health;
    os << (first ? "" : ",\n  ") << "\"" << Escape(source) << "\": {\"state\": \""
       << Escape(h.state()) << "\", \"frames_processed\": " << h.frames_processed()
       << ", \"last_frame\": " << h.last_frame() << ", \"frames_dropped\": " << h.frames_dropped()
       << ", \"bad_messages\": " << h.bad_messages()
       << ", \"step_ms_p50\": " << Num(h.step_ms_p50())
       << ", \"step_ms_p99\": " << Num(h.step_ms_p99()) << ", \"age_s\": " << Num(Age(seen.at, now))
       << "}";
    first = false;
  }
  os << "},\n \"viewer\": {\"bad_messages\": " << s.bad_messages
     << ", \"polls_per_s\": " << Num(polls_.PerSecond()) << "}}\n";
  return os.str();
}

std::string VizServer::StatsJson() const {
  std::ostringstream os;
  os << "{\"polls_per_s\": " << Num(polls_.PerSecond()) << ", \"polls\": " << polls_.total()
     << ", \"images_per_s\": " << Num(images_.PerSecond()) << ", \"images\": " << images_.total()
     << ", \"renders_per_s\": " << Num(renders_.PerSecond())
     << ", \"renders\": " << renders_.total();
  std::lock_guard<std::mutex> lock(report_mutex_);
  os << ", \"client_age_s\": " << Num(Age(report_at_, Clock::now()))
     << ", \"client\": " << (report_.empty() ? "null" : report_) << "}\n";
  return os.str();
}

void VizServer::SetClientReport(std::string json) {
  std::lock_guard<std::mutex> lock(report_mutex_);
  report_ = std::move(json);
  report_at_ = Clock::now();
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
    // Kept verbatim for /api/stats: only something shaped like a JSON object.
    const auto& b = req.body;
    if (b.size() < 2 || b.front() != '{' || b.back() != '}') {
      res.status = 400;
      return;
    }
    SetClientReport(b);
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
