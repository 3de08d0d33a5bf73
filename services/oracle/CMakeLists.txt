cogmap_executable(NAME cogmap-oracle SOURCES main.cpp DEPS cogmap_services_common cogmap_oracle CLI11::CLI11)
