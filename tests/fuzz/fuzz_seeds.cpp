// Writes the seed inputs of fuzz_state, fuzz_region_state, fuzz_msg and fuzz_png (each input's
// first byte is the selector those targets read) into <corpus dir>/{state,region_state,msg,png}:
//   fuzz_seeds tests/fuzz/corpus
// Small valid inputs: the fuzzer mutates them into the paths behind every check.
#include <cogmap/services/convert.h>
#include <cogmap/state/container.h>
#include <cogmapPubSubTypes.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "region_models.h"

namespace {

namespace fs = std::filesystem;
namespace msg = cogmap::msg;

void Write(const fs::path& dir, const std::string& name, char selector, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary | std::ios::trunc);
  out.put(selector);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void WriteStateSeeds(const fs::path& dir, const fs::path& source_dir) {
  cogmap::state::Container c("seed");
  c.Put("hd", std::string("\x08\x01\x10\x02", 4));
  c.PutU64("frame", 42);
  const std::string encoded = cogmap::state::Encode(c);
  Write(dir, "container", 0, encoded);
  Write(dir, "container_payload", 1, encoded.substr(24));
  std::ifstream in(source_dir / "libs/state/testdata/map_pb_v1.pb", std::ios::binary);
  const std::string legacy((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Write(dir, "legacy_map", 0, legacy);
  Write(dir, "legacy_map_payload", 3, legacy.substr(24));
}

// The models' states after a few frames of a straight drive with a new view every 5 frames.
void WriteRegionSeeds(const fs::path& dir) {
  const auto models = cogmap::fuzz::MakeRegionModels();
  for (std::size_t i = 0; i < models.size(); ++i) {
    Write(dir, models[i].part + "_fresh", static_cast<char>(i), models[i].serialize());
  }
  cogmap::hd::HdNetwork hd(cogmap::fuzz::SmallHd());
  cogmap::grid::GridModule grid(cogmap::fuzz::SmallGrid(), 0);
  cogmap::expmap::ExperienceMap map;
  for (std::uint64_t f = 0; f < 20; ++f) {
    cogmap::Odometry odo;
    odo.frame_seq = f;
    odo.t_ns = static_cast<std::int64_t>(f) * 100000000;
    odo.dt = 0.1;
    odo.v = 5.0;
    odo.omega = 0.05;
    odo.T_prev_cur.translation() = Eigen::Vector3d(0, 0, 0.5);
    cogmap::ViewActivation view;
    view.frame_seq = f;
    view.view_id = static_cast<std::uint32_t>(f / 5);
    view.novel = f % 5 == 0;
    view.view_frame_seq = 5 * (f / 5);
    const cogmap::HdState h = hd.Step(odo, &view);
    grid.Step(odo, h.heading, &view);
    cogmap::PlaceCode code;
    code.frame_seq = f;
    code.ids = {static_cast<std::uint32_t>(f % 7), 9};
    code.rates = {0.5f, 0.25f};
    code.n_cells = 40;
    map.Step(odo, code, view, h);
  }
  Write(dir, "hd_driven", 0, hd.SerializeState());
  Write(dir, "grid0_driven", 1, grid.SerializeState());
  Write(dir, "expmap_driven", 3, map.SerializeState());
}

template <typename PubSub, typename Msg>
void WriteMsg(const fs::path& dir, const std::string& name, char selector, Msg m) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  if (!type.serialize(&m, &payload)) throw std::runtime_error(name + ": cannot serialise");
  Write(dir, name, selector,
        std::string(reinterpret_cast<const char*>(payload.data), payload.length));
}

void WriteMsgSeeds(const fs::path& dir) {
  namespace s = cogmap::services;
  cogmap::io::StereoPair pair;
  pair.frame_seq = 3;
  pair.left = cv::Mat(4, 8, CV_8UC1, cv::Scalar(7));
  pair.right = cv::Mat(4, 8, CV_8UC1, cv::Scalar(9));
  WriteMsg<msg::StereoFramePubSubType>(dir, "stereo", 0, s::ToMsg(pair, {}, "player"));
  cogmap::Odometry odo;
  odo.dt = 0.1;
  WriteMsg<msg::OdometryPubSubType>(dir, "odometry", 1, s::ToMsg(odo, "vo"));
  cogmap::ViewActivation view;
  view.covariance.setIdentity();
  WriteMsg<msg::ViewActivationPubSubType>(dir, "view", 2, s::ToMsg(view, "localview"));
  cogmap::HdState hd;
  hd.n_theta = 8;
  hd.n_nu = 3;
  hd.activity.assign(24, 0.5f);
  WriteMsg<msg::HdStatePubSubType>(dir, "hd", 3, s::ToMsg(hd, "hd"));
  cogmap::GridState grid;
  grid.n_theta = 4;
  grid.n_nu = 3;
  grid.sheet.assign(16, 0.25f);
  grid.activity.assign(144, 0.1f);
  WriteMsg<msg::GridStatePubSubType>(dir, "grid", 4, s::ToMsg(grid, "grid0"));
  cogmap::PlaceCode code;
  code.ids = {1, 5};
  code.rates = {0.5f, 1.0f};
  code.n_cells = 10;
  WriteMsg<msg::PlaceCodePubSubType>(dir, "code", 5, s::ToMsg(code, "learned", "dg"));
  cogmap::bvc::BvcActivation bvc;
  bvc.n_directions = 2;
  bvc.n_distances = 2;
  bvc.code = {0.1f, 0.2f, 0.3f, 0.4f};
  WriteMsg<msg::BvcActivationPubSubType>(dir, "bvc", 6, s::ToMsg(bvc, "bvc"));
}

void WritePngSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  const cv::Mat grey(8, 16, CV_8UC1, cv::Scalar(100));
  cv::imwrite((dir / "grey8.png").string(), grey);
  cv::imwrite((dir / "bgr8.png").string(), cv::Mat(8, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((dir / "grey16.png").string(), cv::Mat(8, 16, CV_16UC1, cv::Scalar(1000)));
  cv::imwrite((dir / "bgra8.png").string(), cv::Mat(4, 4, CV_8UC4, cv::Scalar(1, 2, 3, 4)));
  cv::imwrite((dir / "other_size.png").string(), cv::Mat(5, 3, CV_8UC1, cv::Scalar(9)));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds <corpus dir> (run from the source tree)\n";
    return 2;
  }
  const fs::path out(argv[1]);
  WriteStateSeeds(out / "state", fs::current_path());
  WriteRegionSeeds(out / "region_state");
  WriteMsgSeeds(out / "msg");
  WritePngSeeds(out / "png");
  return 0;
}
