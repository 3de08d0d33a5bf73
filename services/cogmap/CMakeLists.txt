cogmap_executable(NAME cogmap SOURCES main.cpp launcher.cpp echo.cpp run.cpp run_files.cpp
  DEPS cogmap_services_common cogmap_io cogmap_eval yaml-cpp CLI11::CLI11)
cogmap_executable(NAME cogmap-mapfile SOURCES mapfile_main.cpp DEPS cogmap_services_common CLI11::CLI11)
cogmap_test(NAME echo_test SOURCES echo_test.cpp echo.cpp DEPS cogmap_services_common cogmap_eval yaml-cpp)
cogmap_test(NAME run_files_test SOURCES run_files_test.cpp run_files.cpp DEPS cogmap_services_common cogmap_eval)
