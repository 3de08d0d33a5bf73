cogmap_library(NAME cogmap_oracle SOURCES src/oracle_odometry.cpp DEPS cogmap_core cogmap_config)
cogmap_test(NAME oracle_test SOURCES src/oracle_odometry_test.cpp DEPS cogmap_oracle)
