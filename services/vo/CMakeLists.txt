cogmap_executable(NAME cogmap-vo SOURCES main.cpp DEPS cogmap_services_common cogmap_vo)
