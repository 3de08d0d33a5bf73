# Multi-process, DDS and deployment tests (unit tests live next to their code).
cogmap_executable(NAME frame_sink SOURCES frame_sink.cpp DEPS cogmap_services_common CLI11::CLI11)
set_target_properties(frame_sink PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
cogmap_test(NAME transport_multiprocess_test SOURCES transport_test.cpp
  DEPS cogmap_services_common LABELS multiprocess TIMEOUT 400)
