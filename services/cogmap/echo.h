#pragma once
#include <string>

namespace cogmap::cli {
// `cogmap topics`: live topics with their types, found by discovery for `wait_s` seconds.
int Topics(int domain, double wait_s);
// `cogmap echo TOPIC`: samples as JSON lines; arrays and images summarised unless `full`.
int Echo(int domain, const std::string& topic, int count, bool full, double timeout_s);
}  // namespace cogmap::cli
