cogmap_executable(NAME cogmap-expmap SOURCES main.cpp snapshot.cpp
  DEPS cogmap_services_common cogmap_expmap cogmap_grid cogmap_plot opencv_imgproc opencv_imgcodecs)
