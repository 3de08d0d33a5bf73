find_package(ZLIB REQUIRED)
cogmap_library(NAME cogmap_services_common SOURCES src/convert.cpp src/progress.cpp src/checkpoint.cpp src/service.cpp src/recipe.cpp src/spawn.cpp src/run_options.cpp src/shm_clean.cpp
  DEPS cogmap_transport cogmap_core cogmap_io cogmap_bvc ZLIB::ZLIB PkgConfig::LIBDEFLATE spdlog::spdlog cogmap_state cogmap_config CLI11::CLI11)
cogmap_test(NAME convert_test SOURCES src/convert_test.cpp DEPS cogmap_services_common)
cogmap_test(NAME checkpoint_test SOURCES src/checkpoint_test.cpp DEPS cogmap_services_common)
cogmap_test(NAME shm_clean_test SOURCES src/shm_clean_test.cpp DEPS cogmap_services_common)
