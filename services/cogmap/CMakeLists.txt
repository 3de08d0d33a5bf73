cogmap_executable(NAME cogmap SOURCES main.cpp launcher.cpp graph.cpp echo.cpp run.cpp run_files.cpp
  DEPS cogmap_services_common cogmap_io cogmap_eval cogmap_grid yaml-cpp CLI11::CLI11)
cogmap_executable(NAME cogmap-bench SOURCES bench_main.cpp bench.cpp run_files.cpp launcher.cpp
  DEPS cogmap_services_common cogmap_eval cogmap_plot CLI11::CLI11)
cogmap_test(NAME bench_test SOURCES bench_test.cpp bench.cpp run_files.cpp launcher.cpp
  DEPS cogmap_services_common cogmap_eval cogmap_plot)
cogmap_executable(NAME cogmap-mapfile SOURCES mapfile_main.cpp DEPS cogmap_services_common CLI11::CLI11)
cogmap_test(NAME echo_test SOURCES echo_test.cpp echo.cpp DEPS cogmap_services_common cogmap_eval yaml-cpp)
cogmap_test(NAME run_files_test SOURCES run_files_test.cpp run_files.cpp DEPS cogmap_services_common cogmap_eval)
cogmap_test(NAME graph_test SOURCES graph_test.cpp graph.cpp launcher.cpp
  DEPS cogmap_services_common cogmap_grid yaml-cpp)
if(TARGET graph_test)
  target_compile_definitions(graph_test PRIVATE COGMAP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
