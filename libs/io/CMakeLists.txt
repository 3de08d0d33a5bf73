cogmap_library(NAME cogmap_io SOURCES src/kitti.cpp
  DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs)
cogmap_test(NAME io_test SOURCES src/kitti_test.cpp DEPS cogmap_io)
