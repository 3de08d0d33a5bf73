cogmap_library(NAME cogmap_transport SOURCES src/node.cpp src/process.cpp
  DEPS cogmap_idl fastrtps fastcdr CLI11::CLI11 Threads::Threads)
cogmap_test(NAME transport_joiner_test SOURCES src/joiner_test.cpp DEPS cogmap_transport)
cogmap_test(NAME transport_node_test SOURCES src/node_test.cpp DEPS cogmap_transport)
