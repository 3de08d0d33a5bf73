find_package(ZLIB REQUIRED)
cogmap_executable(NAME cogmap SOURCES main.cpp launcher.cpp echo.cpp run.cpp
  DEPS cogmap_services_common cogmap_io yaml-cpp CLI11::CLI11 ZLIB::ZLIB spdlog::spdlog)
cogmap_executable(NAME cogmap-mapfile SOURCES mapfile_main.cpp DEPS cogmap_services_common CLI11::CLI11)
cogmap_test(NAME echo_test SOURCES echo_test.cpp echo.cpp DEPS cogmap_services_common yaml-cpp)
