#pragma once
// `cogmap topics` and `cogmap echo`: look at the live DDS traffic of a run from the outside.
// The JSON form is documented in docs/outside-tools.md.
#include <cogmap.h>

#include <string>
#include <vector>

namespace cogmap::cli {

enum class Format { kHuman, kJson };

// `cogmap topics`: live topics with their types, found by discovery for `wait_s` seconds;
// with `all`, every cogmap topic (live or not) with its type and QoS profile.
int Topics(int domain, double wait_s, bool all);
// `cogmap echo TOPIC...`: prints samples of the topics ("all": every topic) from one participant,
// as human text or JSON lines; arrays and images summarised unless `full`. Stops when every
// topic printed `count` samples (count < 0: never) or after `timeout_s` (0: never); 1 if a topic
// printed nothing.
int Echo(int domain, const std::vector<std::string>& topics, int count, Format format, bool full,
         double timeout_s);

// One cogmap topic: name, registered type name ("cogmap::msg::HdState") and QoS profiles.
struct TopicInfo {
  std::string name;
  std::string type;
  std::string writer_profile;
  std::string reader_profile;
};
// Every topic `echo` can print (= every message type of idl/cogmap.idl), by topic name.
std::vector<TopicInfo> KnownTopics();

// One sample as `echo` prints it (JSON: one line; human: several lines), without newline at end.
template <typename T>
std::string FormatSample(const T& sample, Format format, bool full);

}  // namespace cogmap::cli
