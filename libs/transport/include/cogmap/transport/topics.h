#pragma once
// Topic names, types and QoS profiles (docs/architecture.md §2): the same for every deployment.
#include <cogmap.h>
#include <cogmapPubSubTypes.h>

#include <exception>

namespace cogmap::transport {

namespace detail {
inline thread_local bool undecodable_payload = false;
}  // namespace detail

// The generated PubSubType::deserialize lets Fast CDR's BadParamException (a payload whose
// encapsulation is not plain CDR, e.g. another vendor's XCDR2) escape; Fast DDS deserialises
// inside take_next_sample, so in a reader's listener that would end the region (found by
// tests/fuzz/fuzz_msg). This type refuses such a payload instead and notes the failure (also a
// truncated payload's, which Fast DDS would deliver half-filled) for the taker in the same thread.
template <typename Generated>
class CheckedPubSubType : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = Generated::deserialize(payload, data);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) detail::undecodable_payload = true;
    return ok;
  }
};

// Call before take_next_sample; true after it when the payload taken could not be decoded.
inline void ClearUndecodable() { detail::undecodable_payload = false; }
inline bool WasUndecodable() { return detail::undecodable_payload; }

template <typename T>
struct Topic;

#define COGMAP_TOPIC(Type, topic_name, writer_profile, reader_profile) \
  template <>                                                          \
  struct Topic<msg::Type> {                                            \
    using PubSub = CheckedPubSubType<msg::Type##PubSubType>;           \
    static constexpr const char* kName = topic_name;                   \
    static constexpr const char* kWriterProfile = writer_profile;      \
    static constexpr const char* kReaderProfile = reader_profile;      \
  };

COGMAP_TOPIC(StereoFrame, "cogmap/frames/stereo", "cogmap_frames_writer", "cogmap_frames_reader")
COGMAP_TOPIC(Odometry, "cogmap/vo/odometry", "cogmap_data_writer", "cogmap_data_reader")
COGMAP_TOPIC(ViewActivation, "cogmap/localview/activation", "cogmap_data_writer",
             "cogmap_data_reader")
COGMAP_TOPIC(HdState, "cogmap/hd/state", "cogmap_data_writer", "cogmap_data_reader")
COGMAP_TOPIC(GridState, "cogmap/grid/state", "cogmap_data_writer", "cogmap_data_reader")
COGMAP_TOPIC(PlaceCode, "cogmap/dg/code", "cogmap_data_writer", "cogmap_data_reader")
COGMAP_TOPIC(MapUpdate, "cogmap/map/update", "cogmap_map_writer", "cogmap_map_reader")
COGMAP_TOPIC(FrameDone, "cogmap/control/frame_done", "cogmap_control_writer",
             "cogmap_control_reader")
COGMAP_TOPIC(Control, "cogmap/control/command", "cogmap_control_writer", "cogmap_control_reader")
COGMAP_TOPIC(Health, "cogmap/health", "cogmap_health_writer", "cogmap_health_reader")
COGMAP_TOPIC(BvcActivation, "cogmap/bvc/activation", "cogmap_data_writer", "cogmap_data_reader")
#undef COGMAP_TOPIC

}  // namespace cogmap::transport
