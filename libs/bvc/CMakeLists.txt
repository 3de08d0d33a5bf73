cogmap_proto(NAME cogmap_bvc_proto PROTOS proto/bvc.proto)
cogmap_library(NAME cogmap_bvc SOURCES src/boundary.cpp src/registration.cpp src/bvc_cells.cpp
  src/outputs.cpp
  DEPS cogmap_core cogmap_config cogmap_io cogmap_bvc_proto Eigen3::Eigen opencv_core
  opencv_imgproc opencv_calib3d)
add_dependencies(cogmap_bvc cogmap_bvc_proto)
cogmap_test(NAME bvc_test SOURCES src/boundary_test.cpp src/bvc_cells_test.cpp
  src/outputs_test.cpp DEPS cogmap_bvc cogmap_io)
cogmap_benchmark(NAME bench_bvc SOURCES src/bvc_bench.cpp DEPS cogmap_bvc cogmap_io)
