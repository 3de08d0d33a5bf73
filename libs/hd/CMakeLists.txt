cogmap_proto(NAME cogmap_hd_proto PROTOS proto/hd.proto)
cogmap_library(NAME cogmap_hd SOURCES src/hd_network.cpp
  DEPS cogmap_core cogmap_config cogmap_calib cogmap_hd_proto Eigen3::Eigen)
cogmap_internal_headers(NAME cogmap_hd_internal LIBRARY cogmap_hd)
cogmap_test(NAME hd_test SOURCES src/hd_network_test.cpp DEPS cogmap_hd_internal TIMEOUT 120)
cogmap_benchmark(NAME bench_hd SOURCES src/hd_network_bench.cpp DEPS cogmap_hd)
