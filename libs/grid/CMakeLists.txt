cogmap_proto(NAME cogmap_grid_proto PROTOS proto/grid.proto)
cogmap_library(NAME cogmap_grid SOURCES src/grid_module.cpp src/grid_dynamics.cpp
  DEPS cogmap_core cogmap_config cogmap_calib cogmap_grid_proto Eigen3::Eigen)
cogmap_test(NAME grid_test SOURCES src/grid_module_test.cpp DEPS cogmap_grid TIMEOUT 120)
if(TARGET grid_test)
  target_include_directories(grid_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
endif()
cogmap_benchmark(NAME bench_grid SOURCES src/grid_bench.cpp DEPS cogmap_grid)
# The evidence tool draws its heat panels with libs/plot (skipped in a COGMAP_ONLY without it).
if(NOT COGMAP_ONLY OR "plot" IN_LIST COGMAP_ONLY)
  cogmap_executable(NAME grid_evidence SOURCES src/grid_evidence.cpp
    DEPS cogmap_grid cogmap_oracle cogmap_plot cogmap_io CLI11::CLI11
    opencv_core opencv_imgproc opencv_imgcodecs)
endif()
# The neural core's hot loop gains ~2x from AVX2/FMA; off by default for portable binaries.
option(COGMAP_GRID_AVX2 "Compile the grid core with -mavx2 -mfma" OFF)
if(COGMAP_GRID_AVX2)
  target_compile_options(cogmap_grid PRIVATE -mavx2 -mfma)
endif()
