#include "echo.h"

#include <cogmap/transport/node.h>
#include <zlib.h>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

namespace cogmap::cli {
namespace {

using namespace std::chrono_literals;

class Json {
 public:
  Json& Key(const std::string& k) {
    Sep();
    os_ << '"' << k << "\":";
    fresh_ = true;
    return *this;
  }
  Json& Str(const std::string& s) {
    Sep();
    os_ << '"';
    for (char c : s) {
      if (c == '"' || c == '\\') os_ << '\\';
      os_ << c;
    }
    os_ << '"';
    return *this;
  }
  template <typename T>
  Json& Num(T v) {
    Sep();
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) {
        os_ << "null";
        return *this;
      }
      os_.precision(10);
    }
    if constexpr (std::is_same_v<T, bool>) {
      os_ << (v ? "true" : "false");
    } else if constexpr (sizeof(T) == 1) {
      os_ << static_cast<int>(v);
    } else {
      os_ << v;
    }
    return *this;
  }
  Json& Open(char c) {
    Sep();
    os_ << c;
    fresh_ = true;
    return *this;
  }
  Json& Close(char c) {
    os_ << c;
    fresh_ = false;
    return *this;
  }
  template <typename T>
  Json& Array(const std::vector<T>& v, std::vector<std::size_t> shape, bool full) {
    Open('{').Key("shape").Open('[');
    for (auto s : shape) Num(s);
    Close(']');
    if (full) {
      Key("data").Open('[');
      for (const auto& x : v) Num(x);
      Close(']');
    } else if (!v.empty()) {
      double lo = v[0], hi = v[0], sum = 0;
      for (const auto& x : v) {
        lo = std::min<double>(lo, x);
        hi = std::max<double>(hi, x);
        sum += x;
      }
      Key("min").Num(lo).Key("max").Num(hi).Key("sum").Num(sum);
    }
    return Close('}');
  }
  std::string str() const { return os_.str(); }

 private:
  void Sep() {
    if (!fresh_) os_ << ',';
    fresh_ = false;
  }
  std::ostringstream os_;
  bool fresh_ = true;
};

void Header(Json& j, const msg::Header& h) {
  j.Key("header").Open('{').Key("frame_seq").Num(h.frame_seq()).Key("stamp_ns").Num(h.stamp_ns());
  j.Key("source").Str(h.source()).Close('}');
}

void Body(Json& j, const msg::StereoFrame& m, bool full) {
  j.Key("width").Num(m.width()).Key("height").Num(m.height()).Key("fx").Num(m.fx());
  j.Key("fy").Num(m.fy()).Key("cx").Num(m.cx()).Key("cy").Num(m.cy());
  j.Key("baseline").Num(m.baseline()).Key("checksum").Num(m.checksum());
  const std::vector<std::size_t> shape{m.height(), m.width()};
  j.Key("left").Array(m.left(), shape, full).Key("right").Array(m.right(), shape, full);
}
void Body(Json& j, const msg::Odometry& m, bool) {
  j.Key("dt").Num(m.dt()).Key("v").Num(m.v()).Key("omega").Num(m.omega());
  j.Key("T_prev_cur").Open('[');
  for (double x : m.T_prev_cur()) j.Num(x);
  j.Close(']').Key("status").Num(m.status()).Key("quality").Num(m.quality());
  j.Key("oracle").Num(m.oracle());
}
void Body(Json& j, const msg::ViewActivation& m, bool) {
  j.Key("view_id").Num(m.view_id()).Key("novel").Num(m.novel()).Key("score").Num(m.score());
  j.Key("second_score").Num(m.second_score()).Key("valid").Num(m.valid());
}
void Body(Json& j, const msg::HdState& m, bool full) {
  j.Key("heading").Num(m.heading()).Key("omega").Num(m.omega());
  j.Key("n_theta").Num(m.n_theta()).Key("n_nu").Num(m.n_nu());
  j.Key("activity").Array(m.activity(), {m.n_nu(), m.n_theta()}, full);
  j.Key("calibrated").Num(m.calibrated());
}
void Body(Json& j, const msg::GridState& m, bool full) {
  j.Key("grid_module").Num(m.grid_module()).Key("phase_x").Num(m.phase_x());
  j.Key("phase_y").Num(m.phase_y()).Key("n_theta").Num(m.n_theta()).Key("n_nu").Num(m.n_nu());
  j.Key("sheet").Array(m.sheet(), {m.n_theta(), m.n_theta()}, full);
  j.Key("activity").Array(m.activity(), {m.n_nu(), m.n_nu(), m.n_theta(), m.n_theta()}, full);
  j.Key("calibrated").Num(m.calibrated());
}
void Body(Json& j, const msg::PlaceCode& m, bool) {
  j.Key("ids").Open('[');
  for (auto id : m.ids()) j.Num(id);
  j.Close(']').Key("rates").Open('[');
  for (auto r : m.rates()) j.Num(r);
  j.Close(']').Key("sparsity").Num(m.sparsity()).Key("mean").Num(m.mean());
  j.Key("n_cells").Num(m.n_cells()).Key("impl").Str(m.impl());
}
void Body(Json& j, const msg::MapUpdate& m, bool full) {
  j.Key("n_vertices").Num(m.vertices().size()).Key("n_links").Num(m.links().size());
  j.Key("current_vertex").Num(m.current_vertex()).Key("x").Num(m.x()).Key("y").Num(m.y());
  j.Key("theta").Num(m.theta()).Key("loops").Open('[');
  for (const auto& l : m.loops()) {
    j.Open('{').Key("frame").Num(l.frame()).Key("matched_frame").Num(l.matched_frame());
    j.Key("vertex").Num(l.vertex()).Key("matched_vertex").Num(l.matched_vertex()).Close('}');
  }
  j.Close(']');
  if (full) {
    j.Key("vertices").Open('[');
    for (const auto& v : m.vertices()) {
      j.Open('{').Key("id").Num(v.id()).Key("frame_seq").Num(v.frame_seq()).Key("x").Num(v.x());
      j.Key("y").Num(v.y()).Key("theta").Num(v.theta()).Key("view_id").Num(v.view_id()).Close('}');
    }
    j.Close(']').Key("links").Open('[');
    for (const auto& l : m.links()) {
      j.Open('{').Key("from").Num(l.from_vertex()).Key("to").Num(l.to_vertex());
      j.Key("dx").Num(l.dx()).Key("dy").Num(l.dy()).Key("dtheta").Num(l.dtheta());
      j.Key("loop_closure").Num(l.loop_closure()).Close('}');
    }
    j.Close(']');
  }
}
void Body(Json&, const msg::FrameDone&, bool) {}
void Body(Json& j, const msg::Control& m, bool) {
  j.Key("command").Str(m.command()).Key("last_frame").Num(m.last_frame());
}
void Body(Json& j, const msg::Health& m, bool) {
  j.Key("state").Str(m.state()).Key("frames_processed").Num(m.frames_processed());
  j.Key("last_frame").Num(m.last_frame()).Key("frames_dropped").Num(m.frames_dropped());
  j.Key("bad_messages").Num(m.bad_messages()).Key("step_ms_p50").Num(m.step_ms_p50());
  j.Key("step_ms_p99").Num(m.step_ms_p99());
}

template <typename T>
int EchoTyped(int domain, int count, bool full, double timeout_s) {
  transport::Node node(domain, "cogmap-echo");
  auto* reader = node.CreateReader<T>();
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  int printed = 0;
  T sample;
  while (count < 0 || printed < count) {
    if (timeout_s > 0 && std::chrono::steady_clock::now() > deadline) break;
    if (!reader->Take(&sample, 100ms)) continue;
    Json j;
    j.Open('{').Key("topic").Str(transport::Topic<T>::kName);
    Header(j, sample.header());
    Body(j, sample, full);
    j.Close('}');
    std::cout << j.str() << std::endl;
    ++printed;
  }
  if (printed == 0) {
    std::cerr << "no sample on " << transport::Topic<T>::kName << " within " << timeout_s << " s\n";
    return 1;
  }
  return 0;
}

using EchoFn = int (*)(int, int, bool, double);
template <typename T>
std::pair<std::string, EchoFn> Entry() {
  return {transport::Topic<T>::kName, &EchoTyped<T>};
}
const std::map<std::string, EchoFn>& EchoTable() {
  static const std::map<std::string, EchoFn> table{
      Entry<msg::StereoFrame>(), Entry<msg::Odometry>(),  Entry<msg::ViewActivation>(),
      Entry<msg::HdState>(),     Entry<msg::GridState>(), Entry<msg::PlaceCode>(),
      Entry<msg::MapUpdate>(),   Entry<msg::FrameDone>(), Entry<msg::Control>(),
      Entry<msg::Health>()};
  return table;
}

class DiscoveryListener : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    Add(info.info.topicName().to_string(), info.info.typeName().to_string(), "publisher");
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    Add(info.info.topicName().to_string(), info.info.typeName().to_string(), "subscriber");
  }
  std::map<std::string, std::pair<std::string, std::map<std::string, int>>> Snapshot() {
    std::lock_guard<std::mutex> lock(mutex_);
    return topics_;
  }

 private:
  void Add(const std::string& topic, const std::string& type, const std::string& role) {
    std::lock_guard<std::mutex> lock(mutex_);
    topics_[topic].first = type;
    topics_[topic].second[role]++;
  }
  std::mutex mutex_;
  std::map<std::string, std::pair<std::string, std::map<std::string, int>>> topics_;
};

}  // namespace

int Topics(int domain, double wait_s) {
  transport::Node node(domain, "cogmap-topics");
  DiscoveryListener listener;
  eprosima::fastdds::dds::StatusMask mask = eprosima::fastdds::dds::StatusMask::none();
  node.participant()->set_listener(&listener, mask);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>(wait_s * 1000)));
  node.participant()->set_listener(nullptr);
  const auto topics = listener.Snapshot();
  if (topics.empty()) {
    std::cerr << "no topics discovered on domain " << domain << " within " << wait_s << " s\n";
    return 1;
  }
  for (const auto& [name, info] : topics) {
    std::cout << name << "  [" << info.first << "]";
    for (const auto& [role, n] : info.second)
      std::cout << "  " << n << " " << role << (n > 1 ? "s" : "");
    std::cout << "\n";
  }
  return 0;
}

int Echo(int domain, const std::string& topic, int count, bool full, double timeout_s) {
  const auto& table = EchoTable();
  auto it = table.find(topic);
  if (it == table.end()) {
    std::cerr << "unknown topic '" << topic << "'; known topics:";
    for (const auto& [name, fn] : table) std::cerr << " " << name;
    std::cerr << "\n";
    return 2;
  }
  return it->second(domain, count, full, timeout_s);
}

}  // namespace cogmap::cli
