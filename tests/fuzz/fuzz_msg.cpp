// libFuzzer: a sample as it arrives from the network, for each IDL type a region reads with a
// FromMsg check (StereoFrame, Odometry, ViewActivation, HdState, GridState, PlaceCode,
// BvcActivation). The first byte picks the type; the rest is the serialised payload (the 4-byte
// CDR encapsulation, then the fields) that the type the regions register
// (transport::Topic<T>::PubSub) deserialises inside take_next_sample in the reader's listener
// (transport::Reader::on_data_available), then FromMsg checks it. The payload may be refused
// (deserialize false, or FromMsg's reason); nothing may throw or crash, since there an exception
// would end the region.
#include <cogmap/services/convert.h>
#include <cogmap/transport/topics.h>

#include <cstdint>
#include <cstring>
#include <string>

namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

// The type the regions register (transport::CheckedPubSubType over the generated one).
template <typename Msg, typename Check>
void Take(const std::uint8_t* data, std::size_t size, Check check) {
  using PubSub = typename cogmap::transport::Topic<Msg>::PubSub;
  SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  PubSub type;
  Msg m;
  if (!type.deserialize(&payload, &m)) return;
  check(m);
}

template <typename Msg, typename Value>
void TakeInto(const std::uint8_t* data, std::size_t size) {
  Take<Msg>(data, size, [](const Msg& m) {
    Value v;
    cogmap::services::FromMsg(m, &v);
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace msg = cogmap::msg;
  if (size == 0) return 0;
  const std::uint8_t* p = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 7) {
    case 0:
      Take<msg::StereoFrame>(p, n, [](const msg::StereoFrame& m) {
        cogmap::io::StereoPair pair;
        cogmap::io::StereoCalib calib;
        cogmap::services::FromMsg(m, &pair, &calib);
      });
      break;
    case 1:
      TakeInto<msg::Odometry, cogmap::Odometry>(p, n);
      break;
    case 2:
      TakeInto<msg::ViewActivation, cogmap::ViewActivation>(p, n);
      break;
    case 3:
      TakeInto<msg::HdState, cogmap::HdState>(p, n);
      break;
    case 4:
      TakeInto<msg::GridState, cogmap::GridState>(p, n);
      break;
    case 5:
      TakeInto<msg::PlaceCode, cogmap::PlaceCode>(p, n);
      break;
    default:
      TakeInto<msg::BvcActivation, cogmap::bvc::BvcActivation>(p, n);
  }
  return 0;
}
