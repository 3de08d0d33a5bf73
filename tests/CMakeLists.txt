# Multi-process, DDS and deployment tests (unit tests live next to their code).
cogmap_executable(NAME frame_sink SOURCES frame_sink.cpp DEPS cogmap_services_common CLI11::CLI11)
set_target_properties(frame_sink PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
cogmap_executable(NAME inject_sample SOURCES inject_sample.cpp DEPS cogmap_services_common CLI11::CLI11)
set_target_properties(inject_sample PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
cogmap_test(NAME transport_multiprocess_test SOURCES transport_test.cpp
  DEPS cogmap_services_common LABELS multiprocess TIMEOUT 400)

# The example region: one library and one short adapter through the service recipe.
add_library(cogmap_example_region STATIC example_region/heading.cpp)
target_include_directories(cogmap_example_region PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/example_region)
target_compile_options(cogmap_example_region PRIVATE ${COGMAP_WARNINGS})
target_link_libraries(cogmap_example_region PUBLIC cogmap_core cogmap_config)
cogmap_executable(NAME cogmap-example SOURCES example_region/main.cpp
  DEPS cogmap_services_common cogmap_example_region)
set_target_properties(cogmap-example PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
cogmap_test(NAME example_region_test SOURCES example_region_test.cpp
  DEPS cogmap_services_common LABELS multiprocess TIMEOUT 180)

# Deployment tests (deploy/, docker/): shell scripts using tests/deploy_lib.sh; exit 77 = skipped.
function(cogmap_deploy_test name script timeout labels)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} SKIP_RETURN_CODE 77
    LABELS "${labels}"
    ENVIRONMENT "COGMAP_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data;COGMAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};COGMAP_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
endfunction()
if(TARGET cogmap-player AND TARGET frame_sink)
  cogmap_deploy_test(deploy_profiles_test deploy_profiles.sh 60 "deploy")
  cogmap_deploy_test(deploy_compose_config_test deploy_compose_config.sh 60 "deploy;docker_config")
  cogmap_deploy_test(deploy_netns_test deploy_netns.sh 180 "deploy;multiprocess;netns")
  cogmap_deploy_test(deploy_security_test deploy_security.sh 180 "deploy;multiprocess;security")
endif()
if(TARGET cogmap AND TARGET cogmap-vo AND TARGET cogmap-localview AND TARGET cogmap-hd
   AND TARGET cogmap-grid AND TARGET cogmap-dg AND TARGET cogmap-expmap)
  cogmap_deploy_test(deploy_netns_pipeline_test deploy_netns_pipeline.sh 300 "deploy;multiprocess;netns")
  cogmap_deploy_test(deploy_netns_faults_test deploy_netns_faults.sh 400 "deploy;multiprocess;netns")
  cogmap_deploy_test(small_shm_test small_shm.sh 300 "deploy;multiprocess")
  cogmap_deploy_test(busy_domain_test busy_domain.sh 300 "deploy;multiprocess")
  cogmap_deploy_test(bad_samples_test bad_samples.sh 600 "deploy;multiprocess")
  cogmap_deploy_test(bad_frame_test bad_frame.sh 300 "deploy;multiprocess")
  cogmap_deploy_test(recovery_test recovery.sh 480 "deploy;multiprocess")
  cogmap_deploy_test(swap_test swap.sh 300 "deploy;multiprocess")
  cogmap_deploy_test(bench_pipeline_test bench.sh 600 "deploy;multiprocess")
  cogmap_deploy_test(deploy_security_pipeline_test deploy_security_pipeline.sh 300 "deploy;multiprocess;security")
  # Opt-in (COGMAP_DOCKER_TEST=1, after scripts/deploy_docker_setup.sh): builds an image.
  cogmap_deploy_test(deploy_docker_test deploy_docker.sh 5400 "deploy;docker")
endif()
cogmap_test(NAME e2e_test SOURCES e2e_test.cpp DEPS cogmap_services_common yaml-cpp LABELS e2e TIMEOUT 3600)
# Every region's config/<region>.yaml sets every option (not multi-process: it reads config/).
cogmap_test(NAME config_files_test SOURCES config_files_test.cpp
  DEPS cogmap_vo cogmap_oracle cogmap_localview cogmap_hd cogmap_grid cogmap_dg cogmap_expmap
  cogmap_synth cogmap_services_common cogmap_bvc yaml-cpp)
# The evaluation route generators (scripts/): a hill route is one terrain, whatever the lap.
add_test(NAME hill_route_test COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/hill_route_test.py)
cogmap_benchmark(NAME bench_neural_core SOURCES bench_neural_core.cpp
  DEPS cogmap_hd cogmap_grid_internal cogmap_dg cogmap_oracle cogmap_io)
cogmap_executable(NAME bench_transport SOURCES bench_transport.cpp DEPS cogmap_services_common CLI11::CLI11)

# Outside-DDS interoperability (Eclipse Cyclone DDS subscriber); skipped when Cyclone is absent.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cyclone/CMakeLists.txt)
  add_subdirectory(cyclone)
endif()

# libFuzzer targets (tests/fuzz/CMakeLists.txt says how): only when asked, with clang.
option(COGMAP_FUZZ "build the libFuzzer targets of the dataset and config parsers (clang)" OFF)
if(COGMAP_FUZZ)
  add_subdirectory(fuzz)
endif()
