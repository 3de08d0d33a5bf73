# libFuzzer targets for the parsers of outside data, built only when asked (clang):
#   cmake -S . -B build-fuzz -G Ninja -DCOGMAP_FUZZ=ON -DCMAKE_C_COMPILER=clang \
#     -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link"
#   ninja -C build-fuzz fuzz_kitti fuzz_config
#   build-fuzz/tests/fuzz/fuzz_kitti tests/fuzz/corpus/calib -max_total_time=30
add_executable(fuzz_kitti fuzz_kitti.cpp)
target_link_libraries(fuzz_kitti PRIVATE cogmap_io)
add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE cogmap_config cogmap_grid)
foreach(t fuzz_kitti fuzz_config)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
