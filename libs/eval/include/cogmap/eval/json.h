#pragma once
// JSON for the files cogmap writes (metrics.json, health.json, run_info.json, `cogmap echo`,
// the viewer's API): nlohmann::ordered_json, whose objects keep insertion order so the files
// diff readably.
#include <nlohmann/json.hpp>
#include <string>

namespace cogmap::eval {

using Json = nlohmann::ordered_json;

// Serialises `j` with `indent` spaces per level (-1: one line, no spaces). Floating-point
// numbers are written with at most 10 significant digits (metrics do not change in the last
// bits between builds), NaN and infinities as null, invalid UTF-8 replaced instead of thrown.
std::string DumpJson(const Json& j, int indent = 2);

}  // namespace cogmap::eval
