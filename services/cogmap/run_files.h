#pragma once
// The JSON files `cogmap run` leaves in its output folder besides the region outputs:
// health.json (the last Health of every region) and run_info.json (how the run was made).
#include <cogmap.h>
#include <cogmap/eval/json.h>

#include <cstdint>
#include <map>
#include <string>

#include "run.h"

namespace cogmap::cli {

// {source: {frames_processed, frames_dropped, bad_messages, step_ms_p50, step_ms_p99}}, sources
// in the map's order.
eval::Json HealthJson(const std::map<std::string, msg::Health>& health_by_source);
// {dataset, odometry, oracle_odometry, dg_impl, mode, frames, wall_s, frames_per_s}.
eval::Json RunInfoJson(const RunArgs& args, std::uint64_t frames, double wall_s);
// Writes `j` (2-space indent, newline at the end); false when the file cannot be written.
bool WriteJsonFile(const std::string& path, const eval::Json& j);

}  // namespace cogmap::cli
