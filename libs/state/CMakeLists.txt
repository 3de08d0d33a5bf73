# The state container (checkpoints, map.pb). Knows no region: each region serialises its own part.
find_package(ZLIB REQUIRED)
cogmap_proto(NAME cogmap_state_proto PROTOS proto/legacy_map_file.proto)
cogmap_library(NAME cogmap_state
  SOURCES src/container.cpp src/codec.cpp src/legacy_map_file.cpp
  DEPS ZLIB::ZLIB PkgConfig::LIBDEFLATE)
target_link_libraries(cogmap_state PRIVATE cogmap_state_proto)
cogmap_test(NAME state_test SOURCES src/container_test.cpp DEPS cogmap_state)
cogmap_benchmark(NAME bench_state SOURCES src/state_bench.cpp DEPS cogmap_state ZLIB::ZLIB PkgConfig::LIBDEFLATE)
