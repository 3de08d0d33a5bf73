cogmap_proto(NAME cogmap_expmap_proto PROTOS proto/expmap.proto)
cogmap_library(NAME cogmap_expmap
  SOURCES src/experience_map.cpp src/optimize.cpp src/serialization.cpp
          src/outputs.cpp src/synthetic_route.cpp
  DEPS cogmap_core cogmap_config cogmap_expmap_proto Ceres::ceres)
cogmap_test(NAME expmap_test
  SOURCES src/experience_map_test.cpp src/map_part_test.cpp src/outputs_test.cpp
  DEPS cogmap_expmap cogmap_eval cogmap_io cogmap_state)
cogmap_executable(NAME cogmap-expmap-compare SOURCES app/compare_main.cpp
  DEPS cogmap_expmap cogmap_eval cogmap_io CLI11::CLI11)
cogmap_executable(NAME cogmap-expmap-replay SOURCES app/replay_main.cpp
  DEPS cogmap_expmap cogmap_eval cogmap_io CLI11::CLI11)
cogmap_benchmark(NAME bench_expmap SOURCES src/expmap_bench.cpp DEPS cogmap_expmap)
