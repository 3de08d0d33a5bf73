#include "echo.h"

#include <cogmap/eval/json.h>
#include <cogmap/transport/node.h>
#include <cogmap/transport/process.h>

#include <cmath>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>

namespace cogmap::cli {
namespace {

using namespace std::chrono_literals;

// A sample as a tree of named fields: each type is described once (Body) and rendered either as
// one JSON line or as indented text, so both forms always cover the same fields.
class Value {
 public:
  enum class Kind { kAtom, kString, kObject, kList };

  template <typename T>
  static Value Num(T v) {
    Value x(Kind::kAtom);
    std::ostringstream human;
    human.precision(6);
    if constexpr (std::is_same_v<T, bool>) {
      x.json_ = v;
      human << (v ? "true" : "false");
    } else if constexpr (sizeof(T) == 1) {  // octets as numbers
      x.json_ = static_cast<int>(v);
      human << static_cast<int>(v);
    } else {
      x.json_ = v;  // a non-finite float is written as null
      human << v;
    }
    x.human_ = human.str();
    return x;
  }
  static Value Str(const std::string& s) {
    Value x(Kind::kString);
    x.human_ = s;
    x.json_ = s;
    return x;
  }
  static Value Object() { return Value(Kind::kObject); }
  static Value List() { return Value(Kind::kList); }
  // A numeric array with its shape: whole (`full`) or summarised as min/max/sum.
  template <typename T>
  static Value Array(const std::vector<T>& v, const std::vector<std::size_t>& shape, bool full) {
    Value a = Object();
    a.is_array_ = true;
    Value dims = List();
    for (auto s : shape) dims.Push(Num(s));
    a.Add("shape", std::move(dims));
    if (full) {
      Value data = List();
      for (const auto& x : v) data.Push(Num(x));
      a.Add("data", std::move(data));
    } else if (!v.empty()) {
      // Integer arrays (images) keep integer statistics.
      using Acc = std::conditional_t<std::is_integral_v<T>, long long, double>;
      Acc lo = v[0], hi = v[0], sum = 0;
      for (const auto& x : v) {
        lo = std::min<Acc>(lo, x);
        hi = std::max<Acc>(hi, x);
        sum += x;
      }
      a.Add("min", Num(lo)).Add("max", Num(hi)).Add("sum", Num(sum));
    }
    return a;
  }
  template <typename T>
  static Value NumList(const T& v) {
    Value l = List();
    for (const auto& x : v) l.Push(Num(x));
    return l;
  }

  Value& Add(const std::string& key, Value v) {
    fields_.emplace_back(key, std::move(v));
    return *this;
  }
  Value& Extend(Value other) {
    for (auto& f : other.fields_) fields_.push_back(std::move(f));
    return *this;
  }
  Value& Push(Value v) {
    items_.push_back(std::move(v));
    return *this;
  }

  eval::Json ToJson() const {
    if (kind_ == Kind::kAtom || kind_ == Kind::kString) return json_;
    eval::Json j = kind_ == Kind::kObject ? eval::Json::object() : eval::Json::array();
    for (const auto& [key, v] : fields_) j[key] = v.ToJson();
    for (const auto& v : items_) j.push_back(v.ToJson());
    return j;
  }

  // Fields one per line ("key: value"); nested objects indented, lists of objects as "- ..."
  // lines, arrays as "[41 x 256] min .. max .. sum ..".
  void Human(std::ostream& os, int indent) const {
    const std::string pad(indent, ' ');
    for (const auto& [key, v] : fields_) {
      if (v.kind_ == Kind::kObject && !v.is_array_) {
        os << pad << key << ":\n";
        v.Human(os, indent + 2);
      } else if (v.kind_ == Kind::kList && !v.items_.empty() &&
                 v.items_[0].kind_ == Kind::kObject) {
        os << pad << key << ": " << v.items_.size() << "\n";
        for (const auto& item : v.items_) os << pad << "  - " << item.Inline() << "\n";
      } else {
        os << pad << key << ": " << v.Inline() << "\n";
      }
    }
  }
  std::string Inline() const {
    std::ostringstream os;
    if (kind_ == Kind::kAtom || kind_ == Kind::kString) return human_;
    if (is_array_) {
      os << '[';
      const auto& dims = fields_[0].second.items_;
      for (std::size_t i = 0; i < dims.size(); ++i) os << (i ? " x " : "") << dims[i].human_;
      os << ']';
      for (std::size_t i = 1; i < fields_.size(); ++i) {
        os << ' ' << fields_[i].first << ' ' << fields_[i].second.Inline();
      }
      return os.str();
    }
    if (kind_ == Kind::kList) {
      os << '[';
      for (std::size_t i = 0; i < items_.size(); ++i) os << (i ? ", " : "") << items_[i].Inline();
      os << ']';
      return os.str();
    }
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      os << (i ? "  " : "") << fields_[i].first << ' ' << fields_[i].second.Inline();
    }
    return os.str();
  }

 private:
  explicit Value(Kind k) : kind_(k) {}
  Kind kind_;
  bool is_array_ = false;
  eval::Json json_;  // atoms and strings
  std::string human_;
  std::vector<std::pair<std::string, Value>> fields_;
  std::vector<Value> items_;
};

Value HeaderValue(const msg::Header& h) {
  Value v = Value::Object();
  v.Add("frame_seq", Value::Num(h.frame_seq())).Add("stamp_ns", Value::Num(h.stamp_ns()));
  return std::move(v.Add("source", Value::Str(h.source())));
}

using V = Value;

void Body(V& j, const msg::StereoFrame& m, bool full) {
  j.Add("width", V::Num(m.width())).Add("height", V::Num(m.height())).Add("fx", V::Num(m.fx()));
  j.Add("fy", V::Num(m.fy())).Add("cx", V::Num(m.cx())).Add("cy", V::Num(m.cy()));
  j.Add("baseline", V::Num(m.baseline())).Add("checksum", V::Num(m.checksum()));
  const std::vector<std::size_t> shape{m.height(), m.width()};
  j.Add("left", V::Array(m.left(), shape, full)).Add("right", V::Array(m.right(), shape, full));
}
void Body(V& j, const msg::Odometry& m, bool) {
  j.Add("dt", V::Num(m.dt())).Add("v", V::Num(m.v())).Add("omega", V::Num(m.omega()));
  j.Add("T_prev_cur", V::NumList(m.T_prev_cur())).Add("status", V::Num(m.status()));
  j.Add("quality", V::Num(m.quality())).Add("oracle", V::Num(m.oracle()));
}
void Body(V& j, const msg::ViewActivation& m, bool) {
  j.Add("view_id", V::Num(m.view_id())).Add("novel", V::Num(m.novel()));
  j.Add("score", V::Num(m.score())).Add("second_score", V::Num(m.second_score()));
  j.Add("valid", V::Num(m.valid())).Add("verified", V::Num(m.verified()));
  j.Add("view_frame_seq", V::Num(m.view_frame_seq())).Add("inliers", V::Num(m.inliers()));
  j.Add("T_view_cur", V::NumList(m.T_view_cur())).Add("covariance", V::NumList(m.covariance()));
}
void Body(V& j, const msg::BvcActivation& m, bool full) {
  j.Add("stored", V::Num(m.stored())).Add("matched", V::Num(m.matched()));
  j.Add("match_frame_seq", V::Num(m.match_frame_seq())).Add("x", V::Num(m.x()));
  j.Add("y", V::Num(m.y())).Add("yaw", V::Num(m.yaw())).Add("dz", V::Num(m.dz()));
  j.Add("tried", V::Num(m.tried())).Add("fitness", V::Num(m.fitness()));
  j.Add("rms_m", V::Num(m.rms_m())).Add("margin", V::Num(m.margin()));
  j.Add("key_distance", V::Num(m.key_distance())).Add("similarity", V::Num(m.similarity()));
  j.Add("n_points", V::Num(m.n_points())).Add("n_directions", V::Num(m.n_directions()));
  j.Add("n_distances", V::Num(m.n_distances()));
  j.Add("code", V::Array(m.code(), {m.n_directions(), m.n_distances()}, full));
}
void Body(V& j, const msg::HdState& m, bool full) {
  j.Add("heading", V::Num(m.heading())).Add("omega", V::Num(m.omega()));
  j.Add("n_theta", V::Num(m.n_theta())).Add("n_nu", V::Num(m.n_nu()));
  j.Add("activity", V::Array(m.activity(), {m.n_nu(), m.n_theta()}, full));
  j.Add("calibrated", V::Num(m.calibrated()));
}
void Body(V& j, const msg::GridState& m, bool full) {
  j.Add("grid_module", V::Num(m.grid_module())).Add("phase_x", V::Num(m.phase_x()));
  j.Add("phase_y", V::Num(m.phase_y())).Add("n_theta", V::Num(m.n_theta()));
  j.Add("n_nu", V::Num(m.n_nu()));
  j.Add("sheet", V::Array(m.sheet(), {m.n_theta(), m.n_theta()}, full));
  j.Add("activity", V::Array(m.activity(), {m.n_nu(), m.n_nu(), m.n_theta(), m.n_theta()}, full));
  j.Add("calibrated", V::Num(m.calibrated()));
}
void Body(V& j, const msg::PlaceCode& m, bool) {
  j.Add("ids", V::NumList(m.ids())).Add("rates", V::NumList(m.rates()));
  j.Add("sparsity", V::Num(m.sparsity())).Add("mean", V::Num(m.mean()));
  j.Add("n_cells", V::Num(m.n_cells())).Add("impl", V::Str(m.impl()));
}
V Loops(const msg::MapUpdate& m) {
  V loops = V::List();
  for (const auto& l : m.loops()) {
    V x = V::Object();
    x.Add("frame", V::Num(l.frame())).Add("matched_frame", V::Num(l.matched_frame()));
    x.Add("vertex", V::Num(l.vertex())).Add("matched_vertex", V::Num(l.matched_vertex()));
    loops.Push(std::move(x));
  }
  return loops;
}
void Body(V& j, const msg::MapUpdate& m, bool full) {
  j.Add("n_vertices", V::Num(m.vertices().size())).Add("n_links", V::Num(m.links().size()));
  j.Add("current_vertex", V::Num(m.current_vertex())).Add("x", V::Num(m.x()));
  j.Add("y", V::Num(m.y())).Add("theta", V::Num(m.theta())).Add("loops", Loops(m));
  if (!full) return;
  V vertices = V::List(), links = V::List();
  for (const auto& v : m.vertices()) {
    V x = V::Object();
    x.Add("id", V::Num(v.id())).Add("frame_seq", V::Num(v.frame_seq())).Add("x", V::Num(v.x()));
    x.Add("y", V::Num(v.y())).Add("theta", V::Num(v.theta())).Add("view_id", V::Num(v.view_id()));
    vertices.Push(std::move(x));
  }
  for (const auto& l : m.links()) {
    V x = V::Object();
    x.Add("from", V::Num(l.from_vertex())).Add("to", V::Num(l.to_vertex()));
    x.Add("dx", V::Num(l.dx())).Add("dy", V::Num(l.dy())).Add("dtheta", V::Num(l.dtheta()));
    x.Add("loop_closure", V::Num(l.loop_closure()));
    links.Push(std::move(x));
  }
  j.Add("vertices", std::move(vertices)).Add("links", std::move(links));
}
void Body(V&, const msg::FrameDone&, bool) {}
void Body(V& j, const msg::Control& m, bool) {
  j.Add("command", V::Str(transport::IdlName(m.command())))
      .Add("last_frame", V::Num(m.last_frame()));
}
void Body(V& j, const msg::Health& m, bool) {
  j.Add("state", V::Str(transport::IdlName(m.state())))
      .Add("frames_processed", V::Num(m.frames_processed()));
  j.Add("last_frame", V::Num(m.last_frame())).Add("frames_dropped", V::Num(m.frames_dropped()));
  j.Add("bad_messages", V::Num(m.bad_messages())).Add("step_ms_p50", V::Num(m.step_ms_p50()));
  j.Add("step_ms_p99", V::Num(m.step_ms_p99()));
}

// Subscribes to one topic; the returned function prints at most one pending sample.
using PollFn = std::function<bool(std::ostream&)>;
using SubscribeFn = PollFn (*)(transport::Node&, Format, bool);
template <typename T>
PollFn Subscribe(transport::Node& node, Format format, bool full) {
  auto* reader = node.CreateReader<T>();
  return [reader, format, full](std::ostream& os) {
    T sample;
    if (!reader->Take(&sample, 0ms)) return false;
    os << FormatSample(sample, format, full) << std::endl;
    return true;
  };
}

struct Entry {
  TopicInfo info;
  SubscribeFn subscribe;
};
template <typename T>
Entry MakeEntry() {
  using Traits = transport::Topic<T>;
  typename Traits::PubSub type;  // its name is what Fast DDS registers and announces
  return {{Traits::kName, type.getName(), Traits::kWriterProfile, Traits::kReaderProfile},
          &Subscribe<T>};
}
// In the order of idl/cogmap.idl.
const std::vector<Entry>& EchoTable() {
  static const std::vector<Entry> table{
      MakeEntry<msg::StereoFrame>(),    MakeEntry<msg::Odometry>(),
      MakeEntry<msg::ViewActivation>(), MakeEntry<msg::HdState>(),
      MakeEntry<msg::GridState>(),      MakeEntry<msg::PlaceCode>(),
      MakeEntry<msg::MapUpdate>(),      MakeEntry<msg::FrameDone>(),
      MakeEntry<msg::Control>(),        MakeEntry<msg::Health>(),
      MakeEntry<msg::BvcActivation>()};
  return table;
}

struct Endpoints {
  std::string type;
  std::map<std::string, int> count;  // "publisher" / "subscriber" -> n
};

class DiscoveryListener : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != info.DISCOVERED_WRITER) return;
    Add(info.info.topicName().to_string(), info.info.typeName().to_string(), "publisher");
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status != info.DISCOVERED_READER) return;
    Add(info.info.topicName().to_string(), info.info.typeName().to_string(), "subscriber");
  }
  std::map<std::string, Endpoints> Snapshot() {
    std::lock_guard<std::mutex> lock(mutex_);
    return topics_;
  }

 private:
  void Add(const std::string& topic, const std::string& type, const std::string& role) {
    std::lock_guard<std::mutex> lock(mutex_);
    topics_[topic].type = type;
    topics_[topic].count[role]++;
  }
  std::mutex mutex_;
  std::map<std::string, Endpoints> topics_;
};

void PrintEndpoints(const Endpoints& e) {
  for (const auto& [role, n] : e.count) std::cout << "  " << n << " " << role << (n > 1 ? "s" : "");
}

}  // namespace

std::vector<TopicInfo> KnownTopics() {
  std::vector<TopicInfo> out;
  for (const auto& e : EchoTable()) out.push_back(e.info);
  return out;
}

template <typename T>
std::string FormatSample(const T& sample, Format format, bool full) {
  Value body = Value::Object();
  Body(body, sample, full);
  std::ostringstream os;
  if (format == Format::kJson) {
    // The body's fields follow "topic" and "header" at the top level (docs/outside-tools.md).
    Value j = Value::Object();
    j.Add("topic", Value::Str(transport::Topic<T>::kName));
    j.Add("header", HeaderValue(sample.header())).Extend(std::move(body));
    return eval::DumpJson(j.ToJson(), -1);
  }
  const auto& hd = sample.header();
  os << transport::Topic<T>::kName << "  frame " << hd.frame_seq() << "  stamp_ns " << hd.stamp_ns()
     << "  source " << hd.source() << "\n";
  body.Human(os, 2);
  std::string s = os.str();
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

#define COGMAP_FORMAT(T) template std::string FormatSample<msg::T>(const msg::T&, Format, bool);
COGMAP_FORMAT(StereoFrame)
COGMAP_FORMAT(Odometry)
COGMAP_FORMAT(ViewActivation)
COGMAP_FORMAT(HdState)
COGMAP_FORMAT(GridState)
COGMAP_FORMAT(PlaceCode)
COGMAP_FORMAT(MapUpdate)
COGMAP_FORMAT(FrameDone)
COGMAP_FORMAT(Control)
COGMAP_FORMAT(Health)
COGMAP_FORMAT(BvcActivation)
#undef COGMAP_FORMAT

int Topics(int domain, double wait_s, bool all) {
  transport::Node node(domain, "cogmap-topics");
  DiscoveryListener listener;
  eprosima::fastdds::dds::StatusMask mask = eprosima::fastdds::dds::StatusMask::none();
  node.participant()->set_listener(&listener, mask);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>(wait_s * 1000)));
  node.participant()->set_listener(nullptr);
  auto live = listener.Snapshot();
  if (all) {
    // Every cogmap topic, then whatever else lives on the domain.
    for (const auto& t : KnownTopics()) {
      std::cout << t.name << "  [" << t.type << "]  qos " << t.writer_profile << " / "
                << t.reader_profile;
      auto it = live.find(t.name);
      if (it != live.end()) {
        PrintEndpoints(it->second);
        live.erase(it);
      } else {
        std::cout << "  (not live)";
      }
      std::cout << "\n";
    }
  } else if (live.empty()) {
    std::cerr << "no topics discovered on domain " << domain << " within " << wait_s << " s\n";
    return 1;
  }
  for (const auto& [name, e] : live) {
    std::cout << name << "  [" << e.type << "]";
    PrintEndpoints(e);
    std::cout << "\n";
  }
  return 0;
}

int Echo(int domain, const std::vector<std::string>& topics, int count, Format format, bool full,
         double timeout_s) {
  std::vector<const Entry*> chosen;
  for (const auto& name : topics) {
    bool found = false;
    for (const auto& e : EchoTable()) {
      if (name == "all" || e.info.name == name) {
        chosen.push_back(&e);
        found = true;
      }
    }
    if (!found) {
      std::cerr << "unknown topic '" << name << "'; known topics: all";
      for (const auto& e : EchoTable()) std::cerr << " " << e.info.name;
      std::cerr << "\n";
      return 2;
    }
  }
  // One participant for every topic (each extra participant costs discovery traffic).
  transport::Node node(domain, "cogmap-echo", nullptr, transport::Scope::kEveryRun);
  std::vector<PollFn> polls;
  for (const Entry* e : chosen) polls.push_back(e->subscribe(node, format, full));
  std::vector<int> printed(polls.size(), 0);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));
  auto done = [&] {
    if (count < 0) return false;
    for (int n : printed)
      if (n < count) return false;
    return true;
  };
  while (!done()) {
    if (timeout_s > 0 && std::chrono::steady_clock::now() > deadline) break;
    bool any = false;
    for (std::size_t i = 0; i < polls.size(); ++i) {
      if ((count < 0 || printed[i] < count) && polls[i](std::cout)) {
        ++printed[i];
        any = true;
      }
    }
    if (!any) std::this_thread::sleep_for(5ms);
  }
  int silent = 0;
  for (std::size_t i = 0; i < polls.size(); ++i) {
    if (printed[i] > 0) continue;
    std::cerr << "no sample on " << chosen[i]->info.name << " within " << timeout_s << " s\n";
    ++silent;
  }
  return silent ? 1 : 0;
}

}  // namespace cogmap::cli
