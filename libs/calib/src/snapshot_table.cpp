#include "cogmap/calib/snapshot_table.h"

#include "proto/calib.pb.h"  // generated (build tree)

#include <cmath>
#include <stdexcept>
#include <utility>

namespace cogmap::calib {

namespace {
constexpr std::uint32_t kFormatVersion = 1;
}  // namespace

void SnapshotTable::Store(std::uint32_t view_id, std::vector<float> snapshot) {
  table_[view_id] = std::move(snapshot);
}

const std::vector<float>* SnapshotTable::Find(std::uint32_t view_id) const {
  const auto it = table_.find(view_id);
  return it == table_.end() ? nullptr : &it->second;
}

void SnapshotTable::ToProto(pb::SnapshotTable* msg) const {
  msg->Clear();
  msg->set_format_version(kFormatVersion);
  for (const auto& [view_id, values] : table_) {
    pb::Snapshot* s = msg->add_snapshots();
    s->set_view_id(view_id);
    s->mutable_values()->Add(values.begin(), values.end());
  }
}

void SnapshotTable::FromProto(const pb::SnapshotTable& msg, std::size_t expected_length) {
  if (msg.format_version() != kFormatVersion) {
    throw std::runtime_error("SnapshotTable: unsupported format_version " +
                             std::to_string(msg.format_version()) + " (expected " +
                             std::to_string(kFormatVersion) + ")");
  }
  // Build aside and swap in at the end: never half-load.
  std::map<std::uint32_t, std::vector<float>> loaded;
  for (const pb::Snapshot& s : msg.snapshots()) {
    const std::string id = std::to_string(s.view_id());
    if (expected_length > 0 && static_cast<std::size_t>(s.values_size()) != expected_length) {
      throw std::runtime_error("SnapshotTable: snapshot of view " + id + " has " +
                               std::to_string(s.values_size()) + " values, expected " +
                               std::to_string(expected_length));
    }
    for (float v : s.values()) {
      if (!std::isfinite(v)) {
        throw std::runtime_error("SnapshotTable: snapshot of view " + id + " is not finite");
      }
    }
    if (!loaded.emplace(s.view_id(), std::vector<float>(s.values().begin(), s.values().end()))
             .second) {
      throw std::runtime_error("SnapshotTable: duplicate view id " + id);
    }
  }
  table_.swap(loaded);
}

std::string SnapshotTable::Serialize() const {
  pb::SnapshotTable msg;
  ToProto(&msg);
  std::string bytes;
  if (!msg.SerializeToString(&bytes)) {
    throw std::runtime_error("SnapshotTable: protobuf serialisation failed");
  }
  return bytes;
}

void SnapshotTable::Deserialize(const std::string& bytes, std::size_t expected_length) {
  pb::SnapshotTable msg;
  if (!msg.ParseFromString(bytes)) {
    throw std::runtime_error("SnapshotTable: corrupt state (not a cogmap.calib.pb.SnapshotTable)");
  }
  FromProto(msg, expected_length);
}

}  // namespace cogmap::calib
