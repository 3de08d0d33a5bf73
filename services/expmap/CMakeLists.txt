cogmap_executable(NAME cogmap-expmap SOURCES main.cpp DEPS cogmap_services_common cogmap_expmap)
