#pragma once
#include <string>

namespace cogmap::config {

// The shipped whole-system config (config/default.yaml) as the tools find it: beside a build
// (build/bin/<exe> -> ../../config/default.yaml) or an install (../share/cogmap/default.yaml);
// "" when neither exists. Tools that take --config use it when none is given, so that they see
// what `cogmap run` ran with rather than the options structs' in-code defaults.
std::string ShippedSystemConfig();

// ShippedSystemConfig() for a tool run without --config: says on stderr that `tool` reads its
// options from `section` of that file, and throws when there is none.
std::string ShippedSystemConfigFor(const std::string& tool, const std::string& section);

}  // namespace cogmap::config
