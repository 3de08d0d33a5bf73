#pragma once
#include <string>

namespace cogmap::config {

// The shipped whole-system config (config/default.yaml) as the tools find it: beside a build
// (build/bin/<exe> -> ../../config/default.yaml) or an install (../share/cogmap/default.yaml);
// "" when neither exists. Tools that take --config use it when none is given, so that they see
// what `cogmap run` ran with rather than the options structs' in-code defaults.
std::string ShippedSystemConfig();

}  // namespace cogmap::config
