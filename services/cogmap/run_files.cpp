#include "run_files.h"

#include <fstream>

namespace cogmap::cli {

eval::Json HealthJson(const std::map<std::string, msg::Health>& health_by_source) {
  eval::Json j = eval::Json::object();
  for (const auto& [source, h] : health_by_source) {
    j[source] = {{"frames_processed", h.frames_processed()},
                 {"frames_dropped", h.frames_dropped()},
                 {"bad_messages", h.bad_messages()},
                 {"step_ms_p50", h.step_ms_p50()},
                 {"step_ms_p99", h.step_ms_p99()}};
  }
  return j;
}

eval::Json RunInfoJson(const RunArgs& args, std::uint64_t frames, double wall_s) {
  eval::Json j = eval::Json::object();
  j["dataset"] = args.dataset;
  j["odometry"] = args.odometry;
  j["oracle_odometry"] = args.odometry == "oracle";
  j["dg_impl"] = args.dg_impl;
  j["mode"] = args.realtime ? "realtime" : "lockstep";
  j["frames"] = frames;
  j["wall_s"] = wall_s;
  j["frames_per_s"] = wall_s > 0 ? static_cast<double>(frames) / wall_s : 0.0;
  return j;
}

bool WriteJsonFile(const std::string& path, const eval::Json& j) {
  std::ofstream out(path);
  out << eval::DumpJson(j) << "\n";
  return static_cast<bool>(out);
}

}  // namespace cogmap::cli
