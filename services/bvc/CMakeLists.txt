cogmap_executable(NAME cogmap-bvc SOURCES main.cpp
  DEPS cogmap_services_common cogmap_bvc cogmap_expmap)
