cogmap_executable(NAME cogmap-player SOURCES main.cpp DEPS cogmap_services_common spdlog::spdlog)
