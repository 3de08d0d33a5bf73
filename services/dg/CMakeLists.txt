cogmap_executable(NAME cogmap-dg SOURCES main.cpp DEPS cogmap_services_common cogmap_dg cogmap_grid)
