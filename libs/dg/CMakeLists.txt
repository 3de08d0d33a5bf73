cogmap_proto(NAME cogmap_dg_proto PROTOS proto/dg_state.proto)
cogmap_library(NAME cogmap_dg
  SOURCES src/options.cpp src/threshold.cpp src/dentate_gyrus.cpp src/ideal_grid.cpp
  DEPS cogmap_core cogmap_config cogmap_dg_proto Eigen3::Eigen)
cogmap_test(NAME dg_test SOURCES src/threshold_test.cpp src/dentate_gyrus_test.cpp
  DEPS cogmap_dg)
cogmap_benchmark(NAME bench_dg SOURCES src/dg_bench.cpp DEPS cogmap_dg)
# The evidence tools colour their rate maps with libs/plot (skipped in a COGMAP_ONLY without it).
if(NOT COGMAP_ONLY OR "plot" IN_LIST COGMAP_ONLY)
  cogmap_executable(NAME dg_evidence SOURCES src/dg_evidence.cpp
    DEPS cogmap_dg cogmap_plot cogmap_io cogmap_config CLI11::CLI11
    opencv_core opencv_imgproc opencv_imgcodecs)
  # The same evidence with the real attractor modules of libs/grid as input (--grid real). A
  # separate target so that dg_evidence does not depend on another region's library.
  if(EXISTS ${CMAKE_SOURCE_DIR}/libs/grid/CMakeLists.txt)
    cogmap_executable(NAME dg_evidence_grid SOURCES src/dg_evidence.cpp
      DEPS cogmap_dg cogmap_grid cogmap_oracle cogmap_plot cogmap_io cogmap_config CLI11::CLI11
      opencv_core opencv_imgproc opencv_imgcodecs)
    target_compile_definitions(dg_evidence_grid PRIVATE COGMAP_DG_WITH_GRID)
  endif()
endif()
