// libFuzzer: a config file's text, parsed into a typed options struct (the grid section's, which
// has a nested list of modules) as a region does. Refusing it is fine (config::ConfigError or
// another std::exception naming the key and line); crashing is not.
#include <cogmap/config/reader.h>
#include <cogmap/grid/grid_module.h>

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    cogmap::config::ParseString<cogmap::grid::GridOptions>(yaml);
  } catch (const std::exception&) {
  }
  return 0;
}
