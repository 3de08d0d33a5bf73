cogmap_proto(NAME cogmap_localview_proto PROTOS proto/localview.proto)
cogmap_library(NAME cogmap_localview
  SOURCES src/view_template.cpp src/view_geometry.cpp src/local_view_cells.cpp
    src/template_index.cpp
  DEPS cogmap_core cogmap_config cogmap_io cogmap_localview_proto opencv_core opencv_imgproc
  opencv_features2d opencv_calib3d)
# Generated headers must exist before our sources compile.
add_dependencies(cogmap_localview cogmap_localview_proto)
cogmap_internal_headers(NAME cogmap_localview_internal LIBRARY cogmap_localview)
cogmap_test(NAME localview_test
  SOURCES src/local_view_cells_test.cpp src/view_template_test.cpp src/local_view_kitti_test.cpp
    src/view_geometry_test.cpp src/template_index_test.cpp
  DEPS cogmap_localview cogmap_io)
cogmap_benchmark(NAME bench_localview SOURCES src/local_view_bench.cpp
  DEPS cogmap_localview_internal cogmap_io)
