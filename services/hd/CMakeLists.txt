cogmap_executable(NAME cogmap-hd SOURCES main.cpp DEPS cogmap_services_common cogmap_hd)
