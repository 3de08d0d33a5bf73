cogmap_proto(NAME cogmap_hd_proto PROTOS proto/hd.proto)
cogmap_library(NAME cogmap_hd SOURCES src/hd_network.cpp
  DEPS cogmap_core cogmap_config cogmap_calib cogmap_hd_proto Eigen3::Eigen)
cogmap_test(NAME hd_test SOURCES src/hd_network_test.cpp DEPS cogmap_hd TIMEOUT 120)
cogmap_benchmark(NAME bench_hd SOURCES src/hd_network_bench.cpp DEPS cogmap_hd)
# The evidence tool draws its heat panels with libs/plot (skipped in a COGMAP_ONLY without it).
if(NOT COGMAP_ONLY OR "plot" IN_LIST COGMAP_ONLY)
  cogmap_executable(NAME hd_evidence SOURCES src/hd_evidence.cpp
    DEPS cogmap_hd cogmap_oracle cogmap_plot cogmap_io CLI11::CLI11
    opencv_core opencv_imgproc opencv_imgcodecs)
endif()
