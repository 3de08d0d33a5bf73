cogmap_library(NAME cogmap_config SOURCES src/reader.cpp src/shipped.cpp DEPS yaml-cpp)
cogmap_test(NAME config_test SOURCES src/reader_test.cpp DEPS cogmap_config)
target_link_libraries(cogmap_config PRIVATE cogmap_core)
