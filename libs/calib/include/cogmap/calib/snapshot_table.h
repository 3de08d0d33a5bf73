#pragma once
// Calibration memory shared by the attractor networks (HD, grid): a table view id -> activity
// snapshot, taken when a local view is novel and re-injected when that view recurs (the paper's
// "Calibration from Local View Cells"). Generic: a snapshot is just a float vector whose layout
// the owning network defines. Deterministic: iteration and serialisation are in view-id order.
#include <cogmap/calib/injection.h>  // InjectionOptions, kept here for the networks

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace cogmap::calib {

namespace pb {
class SnapshotTable;
}  // namespace pb

class SnapshotTable {
 public:
  // Stores (or replaces) the snapshot of `view_id`.
  void Store(std::uint32_t view_id, std::vector<float> snapshot);
  // The snapshot stored for `view_id`, or nullptr. Valid until the next Store/Deserialize.
  const std::vector<float>* Find(std::uint32_t view_id) const;
  bool Contains(std::uint32_t view_id) const { return table_.count(view_id) != 0; }
  std::size_t size() const { return table_.size(); }
  bool empty() const { return table_.empty(); }
  void Clear() { table_.clear(); }
  // All entries in ascending view-id order.
  const std::map<std::uint32_t, std::vector<float>>& entries() const { return table_; }

  // Binary protobuf (cogmap.calib.pb.SnapshotTable).
  std::string Serialize() const;
  // Replaces the whole table. Throws std::runtime_error on corrupt input, leaving the table
  // unchanged. When expected_length > 0, every snapshot must have that many values.
  void Deserialize(const std::string& bytes, std::size_t expected_length = 0);

  // The same through the message, for embedding into a network's own state message.
  void ToProto(pb::SnapshotTable* msg) const;
  void FromProto(const pb::SnapshotTable& msg, std::size_t expected_length = 0);

 private:
  std::map<std::uint32_t, std::vector<float>> table_;
};

}  // namespace cogmap::calib
