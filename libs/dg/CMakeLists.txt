cogmap_proto(NAME cogmap_dg_proto PROTOS proto/dg_state.proto)
cogmap_library(NAME cogmap_dg
  SOURCES src/options.cpp src/threshold.cpp src/dentate_gyrus.cpp src/ideal_grid.cpp
  DEPS cogmap_core cogmap_config cogmap_dg_proto Eigen3::Eigen PkgConfig::LIBDEFLATE)
cogmap_test(NAME dg_test SOURCES src/threshold_test.cpp src/dentate_gyrus_test.cpp
  DEPS cogmap_dg)
cogmap_benchmark(NAME bench_dg SOURCES src/dg_bench.cpp DEPS cogmap_dg)
