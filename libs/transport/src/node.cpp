#include "cogmap/transport/node.h"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <cstdlib>
#include <filesystem>
#include <thread>

namespace edds = eprosima::fastdds::dds;
namespace fs = std::filesystem;

namespace cogmap::transport {

std::string ProfilesFile() {
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE")) return env;
  if (const char* src = std::getenv("COGMAP_SOURCE_DIR")) {
    const fs::path p = fs::path(src) / "deploy/dds/profiles.xml";
    if (fs::exists(p)) return p.string();
  }
  // build/bin/<exe> → ../../deploy/dds/profiles.xml; also /etc/cogmap for containers.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (const fs::path& p :
       {exe.parent_path() / "../../deploy/dds/profiles.xml",
        exe.parent_path() / "../share/cogmap/profiles.xml", fs::path("/etc/cogmap/profiles.xml")}) {
    if (!ec && fs::exists(p)) return fs::canonical(p).string();
  }
  return "";
}

Node::Node(int domain_id, const std::string& name) : name_(name) {
  auto* factory = edds::DomainParticipantFactory::get_instance();
  const std::string profiles = ProfilesFile();
  if (profiles.empty()) throw TransportError("no DDS profiles file (deploy/dds/profiles.xml)");
  if (factory->load_XML_profiles_file(profiles) != ReturnCode_t::RETCODE_OK) {
    throw TransportError(profiles + ": cannot load DDS XML profiles");
  }
  edds::DomainParticipantQos qos;
  factory->get_participant_qos_from_profile("cogmap_participant", qos);
  qos.name(name);
  participant_ = factory->create_participant(domain_id, qos);
  if (!participant_)
    throw TransportError("cannot create DDS participant on domain " + std::to_string(domain_id));
  publisher_ = participant_->create_publisher(edds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(edds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw TransportError("cannot create publisher/subscriber");
}

Node::~Node() {
  if (participant_) {
    participant_->delete_contained_entities();
    edds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

edds::Topic* Node::GetTopic(const std::string& name, edds::TopicDataType* type) {
  edds::TypeSupport support(type);
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  support.register_type(participant_);
  edds::Topic* topic =
      participant_->create_topic(name, support.get_type_name(), edds::TOPIC_QOS_DEFAULT);
  if (!topic) throw TransportError("cannot create topic " + name);
  topics_[name] = topic;
  return topic;
}

}  // namespace cogmap::transport
