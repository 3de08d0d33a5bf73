cogmap_library(NAME cogmap_vo
  SOURCES src/image.cpp src/stereo_points.cpp src/rig_offset.cpp src/tracker.cpp src/window_optimizer.cpp src/vo.cpp
  DEPS cogmap_core cogmap_config cogmap_io Ceres::ceres opencv_core opencv_imgproc)
cogmap_test(NAME vo_test SOURCES src/vo_test.cpp DEPS cogmap_vo)
cogmap_benchmark(NAME bench_vo SOURCES src/vo_bench.cpp DEPS cogmap_vo)
cogmap_executable(NAME cogmap-vo-run SOURCES app/vo_run_main.cpp DEPS cogmap_vo cogmap_eval opencv_imgproc opencv_imgcodecs CLI11::CLI11)
