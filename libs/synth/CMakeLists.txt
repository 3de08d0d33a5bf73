find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
cogmap_library(NAME cogmap_synth
  SOURCES src/options.cpp src/world.cpp src/renderer.cpp src/city_route.cpp src/dataset_writer.cpp
  DEPS cogmap_io cogmap_config Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs TBB::tbb ZLIB::ZLIB)
# No errno from sqrt & co: lets the compiler inline them in the per-pixel code (no other effect).
target_compile_options(cogmap_synth PRIVATE -fno-math-errno)
cogmap_executable(NAME cogmap-synth SOURCES app/synth_main.cpp DEPS cogmap_synth CLI11::CLI11)
cogmap_test(NAME synth_test
  SOURCES src/world_test.cpp src/renderer_test.cpp src/city_route_test.cpp src/options_test.cpp
  DEPS cogmap_synth)
cogmap_benchmark(NAME bench_synth SOURCES src/synth_bench.cpp DEPS cogmap_synth)
