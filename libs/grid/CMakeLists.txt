cogmap_proto(NAME cogmap_grid_proto PROTOS proto/grid.proto)
cogmap_library(NAME cogmap_grid SOURCES src/grid_module.cpp src/grid_dynamics.cpp
  DEPS cogmap_core cogmap_config cogmap_calib cogmap_grid_proto Eigen3::Eigen)
cogmap_internal_headers(NAME cogmap_grid_internal LIBRARY cogmap_grid)
cogmap_test(NAME grid_test SOURCES src/grid_module_test.cpp DEPS cogmap_grid_internal TIMEOUT 120)
cogmap_benchmark(NAME bench_grid SOURCES src/grid_bench.cpp DEPS cogmap_grid_internal)
# The neural core's hot loop gains ~2x from AVX2/FMA; off by default for portable binaries.
option(COGMAP_GRID_AVX2 "Compile the grid core with -mavx2 -mfma" OFF)
if(COGMAP_GRID_AVX2)
  target_compile_options(cogmap_grid PRIVATE -mavx2 -mfma)
endif()
