cogmap_library(NAME cogmap_transport SOURCES src/node.cpp src/process.cpp
  DEPS cogmap_idl fastrtps fastcdr CLI11::CLI11 Threads::Threads)
target_link_libraries(cogmap_transport PRIVATE cogmap_core)
cogmap_test(NAME transport_joiner_test SOURCES src/joiner_test.cpp)
if(TARGET transport_joiner_test)  # header-only: checked with AddressSanitizer and UBSan
  target_include_directories(transport_joiner_test PRIVATE include)
  target_compile_options(transport_joiner_test PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(transport_joiner_test PRIVATE -fsanitize=address,undefined)
endif()
cogmap_test(NAME transport_node_test SOURCES src/node_test.cpp DEPS cogmap_transport)
cogmap_test(NAME transport_prefetch_test SOURCES src/prefetch_test.cpp DEPS Threads::Threads)
if(TARGET transport_prefetch_test)  # header-only and threaded: checked with ThreadSanitizer
  target_include_directories(transport_prefetch_test PRIVATE include)
  target_compile_options(transport_prefetch_test PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(transport_prefetch_test PRIVATE -fsanitize=thread)
endif()
