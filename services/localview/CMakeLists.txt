cogmap_executable(NAME cogmap-localview SOURCES main.cpp DEPS cogmap_services_common cogmap_localview)
