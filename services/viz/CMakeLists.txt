# cogmap-viz: live neural-state viewer (web page). cpp-httplib from Debian (libcpp-httplib-dev):
# its pkg-config flags carry the defines the shared library was built with.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
cogmap_library(NAME cogmap_viz SOURCES src/live_state.cpp src/panels.cpp src/server.cpp
  DEPS cogmap_transport cogmap_core cogmap_plot cogmap_eval PkgConfig::HTTPLIB opencv_imgproc opencv_imgcodecs)
# The page is one raw string literal longer than C++98's minimum (4095).
target_compile_options(cogmap_viz PRIVATE -Wno-overlength-strings)
cogmap_executable(NAME cogmap-viz SOURCES main.cpp DEPS cogmap_viz spdlog::spdlog CLI11::CLI11)
cogmap_test(NAME viz_test SOURCES test/viz_test.cpp DEPS cogmap_viz LABELS viz)

# Browser test: a lockstep run with the viewer and headless Chromium (77 = skipped: no chromium
# or the pipeline is not built).
if(COGMAP_BUILD_TESTS)
  add_test(NAME viz_browser_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/viz_browser_test.sh
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  # RUN_SERIAL: the test measures the page's update rate on the wall clock; with other tests on
  # the two cores headless Chromium was starved (4.8 page updates/s once, 6.4-9 when alone).
  set_tests_properties(viz_browser_test PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
    LABELS "multiprocess;viz"
    ENVIRONMENT "COGMAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};COGMAP_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
endif()
