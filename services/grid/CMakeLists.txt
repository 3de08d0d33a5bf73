cogmap_executable(NAME cogmap-grid SOURCES main.cpp DEPS cogmap_services_common cogmap_grid)
