# libFuzzer targets for the parsers of outside data, built only when asked (clang; scripts/test.sh
# makes this build in build-fuzz, with the libraries under ASan + UBSan, and runs each target for
# a bounded time: scripts/fuzz.sh):
#   cmake -S . -B build-fuzz -G Ninja -DCOGMAP_FUZZ=ON -DCMAKE_C_COMPILER=clang \
#     -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link"
#   ninja -C build-fuzz fuzz_kitti fuzz_config fuzz_state fuzz_region_state fuzz_msg fuzz_png
#   build-fuzz/bin/fuzz_kitti tests/fuzz/corpus/calib -max_total_time=30
# The seeds of fuzz_state, fuzz_region_state, fuzz_msg and fuzz_png are written by
# `build-fuzz/bin/fuzz_seeds tests/fuzz/corpus` (run from the source tree).
find_package(ZLIB REQUIRED)
set(COGMAP_FUZZ_TARGETS fuzz_kitti fuzz_config fuzz_state fuzz_region_state fuzz_msg fuzz_png)
add_executable(fuzz_kitti fuzz_kitti.cpp)
target_link_libraries(fuzz_kitti PRIVATE cogmap_io)
add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE cogmap_config cogmap_grid)
add_executable(fuzz_state fuzz_state.cpp)
target_link_libraries(fuzz_state PRIVATE cogmap_state ZLIB::ZLIB)
add_executable(fuzz_region_state fuzz_region_state.cpp)
target_link_libraries(fuzz_region_state PRIVATE cogmap_hd cogmap_grid cogmap_dg cogmap_expmap
  cogmap_localview cogmap_bvc)
add_executable(fuzz_msg fuzz_msg.cpp)
target_link_libraries(fuzz_msg PRIVATE cogmap_services_common)
add_executable(fuzz_png fuzz_png.cpp)
target_link_libraries(fuzz_png PRIVATE cogmap_io)
foreach(t ${COGMAP_FUZZ_TARGETS})
  target_compile_options(${t} PRIVATE ${COGMAP_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_compile_options(fuzz_seeds PRIVATE ${COGMAP_WARNINGS})
target_link_libraries(fuzz_seeds PRIVATE cogmap_services_common cogmap_state cogmap_hd cogmap_grid
  cogmap_dg cogmap_expmap cogmap_localview cogmap_bvc)
add_custom_target(fuzz_all DEPENDS ${COGMAP_FUZZ_TARGETS})
