#include "cogmap/transport/node.h"

#include <cogmap/core/installed_file.h>

#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <sys/statvfs.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace edds = eprosima::fastdds::dds;
namespace fs = std::filesystem;

namespace cogmap::transport {

std::string ProfilesFile() {
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE")) return env;
  if (const char* src = std::getenv("COGMAP_SOURCE_DIR")) {
    const fs::path p = fs::path(src) / "deploy/dds/profiles.xml";
    if (fs::exists(p)) return p.string();
  }
  // Also /etc/cogmap for containers.
  return FindBesideExecutable({"../../deploy/dds/profiles.xml", "../share/cogmap/profiles.xml",
                               "/etc/cogmap/profiles.xml"});
}

bool ShmFits(const ShmSpace& space, std::uint64_t segment_bytes) {
  return space.total_bytes >= kShmSegmentsPerMachine * segment_bytes &&
         space.free_bytes >= 2 * segment_bytes;
}

std::optional<ShmSpace> MeasureShm(const std::string& dir) {
  struct statvfs st {};
  if (statvfs(dir.c_str(), &st) != 0) return std::nullopt;
  return ShmSpace{static_cast<std::uint64_t>(st.f_blocks) * st.f_frsize,
                  static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize};
}

namespace {

using TransportList =
    std::vector<std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface>>;

const eprosima::fastdds::rtps::SharedMemTransportDescriptor* FindShm(const TransportList& list) {
  for (const auto& t : list) {
    if (auto* shm =
            dynamic_cast<const eprosima::fastdds::rtps::SharedMemTransportDescriptor*>(t.get())) {
      return shm;
    }
  }
  return nullptr;
}

// COGMAP_SHM=off|on|auto (default auto): whether this participant may use shared memory.
bool ShmWanted(std::uint64_t segment_bytes) {
  const char* env = std::getenv("COGMAP_SHM");
  const std::string mode = env ? env : "auto";
  if (mode == "off") return false;
  if (mode == "on") return true;
  if (mode != "auto") throw TransportError("COGMAP_SHM=" + mode + ": expected off, on or auto");
  const auto space = MeasureShm("/dev/shm");
  if (space && ShmFits(*space, segment_bytes)) return true;
  // Once per process: Fast DDS would map segments that tmpfs cannot back (SIGBUS on write).
  static bool warned = false;
  if (!warned) {
    warned = true;
    std::cerr << "warning: /dev/shm "
              << (space ? std::to_string(space->total_bytes >> 20) + " MB, " +
                              std::to_string(space->free_bytes >> 20) + " MB free"
                        : std::string("missing"))
              << " is too small for shared-memory transport (needs "
              << ((kShmSegmentsPerMachine * segment_bytes) >> 20)
              << " MB); using UDP on loopback instead\n";
  }
  return false;
}

// COGMAP_DDS_LOG=error|warning|info: Fast DDS's own log level (default error), for diagnosing
// discovery and DDS Security handshakes (its warnings name the entity and the failing step).
void SetDdsLogLevel() {
  const char* env = std::getenv("COGMAP_DDS_LOG");
  if (!env || !*env) return;
  const std::string level = env;
  using edds::Log;
  if (level == "error") {
    Log::SetVerbosity(Log::Error);
  } else if (level == "warning") {
    Log::SetVerbosity(Log::Warning);
  } else if (level == "info") {
    Log::SetVerbosity(Log::Info);
  } else {
    throw TransportError("COGMAP_DDS_LOG=" + level + ": expected error, warning or info");
  }
}

void DropShmIfTooSmall(edds::DomainParticipantQos* qos) {
  auto& list = qos->transport().user_transports;
  const auto* shm = FindShm(list);
  if (!shm || ShmWanted(shm->segment_size())) return;
  list.erase(
      std::remove_if(list.begin(), list.end(), [shm](const auto& t) { return t.get() == shm; }),
      list.end());
  if (list.empty()) qos->transport().use_builtin_transports = true;
}

}  // namespace

std::string RunPartition() {
  const char* id = std::getenv(kRunEnv);
  return id && *id ? std::string("cogmap-run-") + id : "";
}

Node::Node(int domain_id, const std::string& name, edds::DomainParticipantListener* listener,
           Scope scope)
    : name_(name) {
  SetDdsLogLevel();
  auto* factory = edds::DomainParticipantFactory::get_instance();
  const std::string profiles = ProfilesFile();
  if (profiles.empty()) throw TransportError("no DDS profiles file (deploy/dds/profiles.xml)");
  if (factory->load_XML_profiles_file(profiles) != ReturnCode_t::RETCODE_OK) {
    throw TransportError(profiles + ": cannot load DDS XML profiles");
  }
  edds::DomainParticipantQos qos;
  factory->get_participant_qos_from_profile("cogmap_participant", qos);
  qos.name(name);
  DropShmIfTooSmall(&qos);
  // Our own listener only hears discovery (mask none): a data status on it would take the
  // readers' on_data_available away.
  participant_ =
      listener ? factory->create_participant(domain_id, qos, listener)
               : factory->create_participant(domain_id, qos, &watch_, edds::StatusMask::none());
  if (!participant_)
    throw TransportError("cannot create DDS participant on domain " + std::to_string(domain_id));
  edds::PublisherQos pub_qos = edds::PUBLISHER_QOS_DEFAULT;
  edds::SubscriberQos sub_qos = edds::SUBSCRIBER_QOS_DEFAULT;
  if (const std::string run = RunPartition(); !run.empty()) {
    pub_qos.partition().push_back(run.c_str());
    sub_qos.partition().push_back(run.c_str());
  } else if (scope == Scope::kEveryRun) {
    sub_qos.partition().push_back("*");  // every run's partition
    sub_qos.partition().push_back("");   // and the default one ("*" alone does not match it)
  }
  publisher_ = participant_->create_publisher(pub_qos);
  subscriber_ = participant_->create_subscriber(sub_qos);
  if (!publisher_ || !subscriber_) throw TransportError("cannot create publisher/subscriber");
}

void PeerWatch::on_participant_discovery(
    edds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Info::DISCOVERED_PARTICIPANT || info.status == Info::CHANGED_QOS_PARTICIPANT) {
    names_[info.info.m_guid] = info.info.m_participantName.to_string();
  } else {
    names_.erase(info.info.m_guid);
  }
}

void PeerWatch::onParticipantAuthentication(
    edds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) {
  using Info = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo;
  std::lock_guard<std::mutex> lock(mutex_);
  secured_ = true;
  if (info.status == Info::AUTHORIZED_PARTICIPANT) {
    authenticated_.insert(info.guid);
  } else {
    authenticated_.erase(info.guid);
  }
}

std::vector<std::string> PeerWatch::Peers() const {
  std::vector<std::string> out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [guid, name] : names_) {
      const bool pending = secured_ && authenticated_.count(guid) == 0;
      out.push_back(name + (pending ? " (not authenticated)" : ""));
    }
  }
  std::sort(out.begin(), out.end());
  return out;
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
