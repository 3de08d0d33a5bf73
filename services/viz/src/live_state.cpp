#include "cogmap/viz/live_state.h"

#include <cogmap/transport/node.h>

#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <vector>

namespace edds = eprosima::fastdds::dds;

namespace cogmap::viz {

void LiveState::Put(std::shared_ptr<const msg::GridState> s) {
  const std::uint32_t m = s->grid_module();
  if (m >= state_.grid.size()) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++state_.bad_messages;
    return;
  }
  Store(&state_.grid[m], std::move(s));
}

void LiveState::Put(std::shared_ptr<const msg::Health> s) {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  state_.health[s->header().source()] = {*s, now};
}

namespace {

// Takes every sample as it arrives and hands over the newest; the copy out of the DDS history
// is the only work done on the DDS thread.
template <typename T>
class LatestListener : public edds::DataReaderListener {
 public:
  explicit LatestListener(LiveState* state) : state_(state) {}
  void on_data_available(edds::DataReader* reader) override {
    edds::SampleInfo info;
    while (true) {
      auto sample = std::make_shared<T>();
      if (reader->take_next_sample(sample.get(), &info) != ReturnCode_t::RETCODE_OK) break;
      if (info.valid_data) state_->Put(std::shared_ptr<const T>(std::move(sample)));
    }
  }

 private:
  LiveState* state_;
};

edds::DataReaderQos ViewerQos(int depth) {
  edds::DataReaderQos q = edds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = edds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = edds::VOLATILE_DURABILITY_QOS;
  q.history().kind = edds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  // Unbounded sequences (images, activity arrays): as the pipeline's own readers.
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  return q;
}

}  // namespace

struct Subscription::Impl {
  edds::DomainParticipant* participant = nullptr;
  edds::Subscriber* subscriber = nullptr;
  std::vector<edds::DataReader*> readers;
  std::vector<std::unique_ptr<edds::DataReaderListener>> listeners;

  edds::Topic* GetTopic(const char* name, edds::TopicDataType* type) {
    edds::TypeSupport support(type);
    if (auto* d = participant->lookup_topicdescription(name)) {
      if (auto* t = dynamic_cast<edds::Topic*>(d)) return t;
    }
    support.register_type(participant);
    auto* t = participant->create_topic(name, support.get_type_name(), edds::TOPIC_QOS_DEFAULT);
    if (!t) throw transport::TransportError(std::string("cannot create topic ") + name);
    return t;
  }

  template <typename T>
  void Add(LiveState* state, int depth) {
    using Traits = transport::Topic<T>;
    auto* topic = GetTopic(Traits::kName, new typename Traits::PubSub());
    auto listener = std::make_unique<LatestListener<T>>(state);
    auto* r = subscriber->create_datareader(topic, ViewerQos(depth), listener.get());
    if (!r)
      throw transport::TransportError(std::string("cannot create reader for ") + Traits::kName);
    readers.push_back(r);
    listeners.push_back(std::move(listener));
  }
};

Subscription::Subscription(transport::Node* node, LiveState* state) : impl_(new Impl) {
  impl_->participant = node->participant();
  // The node's partitions (every run, or $COGMAP_RUN's): a default subscriber would only see
  // regions started by hand.
  impl_->subscriber = impl_->participant->create_subscriber(node->subscriber()->get_qos());
  if (!impl_->subscriber) throw transport::TransportError("cannot create the viewer's subscriber");
  // Depth: the listener takes at once, so 1 would do; a little more rides out a busy moment.
  // The keyless grid and health topics carry several sources each.
  impl_->Add<msg::StereoFrame>(state, 1);
  impl_->Add<msg::Odometry>(state, 2);
  impl_->Add<msg::ViewActivation>(state, 2);
  impl_->Add<msg::HdState>(state, 2);
  impl_->Add<msg::GridState>(state, 6);
  impl_->Add<msg::PlaceCode>(state, 2);
  impl_->Add<msg::MapUpdate>(state, 1);
  impl_->Add<msg::FrameDone>(state, 2);
  impl_->Add<msg::BvcActivation>(state, 2);
  impl_->Add<msg::Health>(state, 16);
}

Subscription::~Subscription() {
  for (auto* r : impl_->readers) {
    r->set_listener(nullptr);
    impl_->subscriber->delete_datareader(r);
  }
  impl_->participant->delete_subscriber(impl_->subscriber);
}

}  // namespace cogmap::viz
