cogmap_proto(NAME cogmap_calib_proto PROTOS proto/calib.proto)
cogmap_library(NAME cogmap_calib SOURCES src/snapshot_table.cpp src/injection.cpp
  DEPS cogmap_core cogmap_config cogmap_calib_proto)
cogmap_test(NAME calib_test SOURCES src/snapshot_table_test.cpp src/injection_test.cpp
  DEPS cogmap_calib TIMEOUT 60)
