#pragma once
// Free conversions between the libraries' plain structs and the IDL types. FromMsg returns an
// empty string on success, otherwise why the sample is malformed (the service drops and counts
// it in Health; it never crashes on a bad message).
#include <cogmap.h>
#include <cogmap/bvc/bvc_cells.h>
#include <cogmap/core/types.h>
#include <cogmap/io/kitti.h>
#include <cogmap/services/fill.h>

#include <optional>
#include <string>

namespace cogmap::services {

std::uint32_t Crc32(const cv::Mat& left, const cv::Mat& right);

msg::StereoFrame ToMsg(const io::StereoPair& pair, const io::StereoCalib& calib,
                       const std::string& source);
std::string FromMsg(const msg::StereoFrame& m, io::StereoPair* pair, io::StereoCalib* calib);

msg::Odometry ToMsg(const Odometry& o, const std::string& source);
std::string FromMsg(const msg::Odometry& m, Odometry* o);

msg::ViewActivation ToMsg(const ViewActivation& v, const std::string& source);
std::string FromMsg(const msg::ViewActivation& m, ViewActivation* v);

msg::HdState ToMsg(const HdState& s, const std::string& source);
std::string FromMsg(const msg::HdState& m, HdState* s);

msg::GridState ToMsg(const GridState& s, const std::string& source);
std::string FromMsg(const msg::GridState& m, GridState* s);

msg::PlaceCode ToMsg(const PlaceCode& c, const std::string& impl, const std::string& source);
std::string FromMsg(const msg::PlaceCode& m, PlaceCode* c);

msg::BvcActivation ToMsg(const bvc::BvcActivation& a, const std::string& source);
std::string FromMsg(const msg::BvcActivation& m, bvc::BvcActivation* a);

// Converts m and stores it in a joiner slot.
template <typename Msg, typename T>
FillResult FillSlot(const Msg& m, std::optional<T>* slot) {
  T value;
  std::string err = FromMsg(m, &value);
  if (!err.empty()) return FillResult::Malformed(std::move(err));
  if (slot->has_value()) return FillResult::Duplicate();
  *slot = std::move(value);
  return FillResult::Stored();
}

// A StereoFrame into a joiner slot (and its calibration, if asked for).
FillResult FillStereo(const msg::StereoFrame& m, std::optional<io::StereoPair>* slot,
                      std::optional<io::StereoCalib>* calib = nullptr);

msg::Header MakeHeader(std::uint64_t frame_seq, std::int64_t t_ns, const std::string& source);

}  // namespace cogmap::services
