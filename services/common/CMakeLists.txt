find_package(ZLIB REQUIRED)
cogmap_library(NAME cogmap_services_common SOURCES src/convert.cpp src/progress.cpp
  DEPS cogmap_transport cogmap_core cogmap_io ZLIB::ZLIB spdlog::spdlog)
cogmap_test(NAME convert_test SOURCES src/convert_test.cpp DEPS cogmap_services_common)
