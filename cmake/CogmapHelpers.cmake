# Warnings are errors for our own code only (generated DDS code is exempt).
set(COGMAP_WARNINGS -Wall -Wextra -Wpedantic -Werror -Wno-deprecated-declarations)

# cogmap_library(NAME name SOURCES ... DEPS ...): a static library libs/<x> with include/ public.
function(cogmap_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_library(${A_NAME} STATIC ${A_SOURCES})
  target_include_directories(${A_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(${A_NAME} PRIVATE ${COGMAP_WARNINGS})
  target_link_libraries(${A_NAME} PUBLIC ${A_DEPS})
  set_target_properties(${A_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# cogmap_internal_headers(NAME name LIBRARY lib): the narrow headers in libs/<x>/src (hooks for
# evidence tools, benchmarks and tests; not the library's contract) as a target of their own.
function(cogmap_internal_headers)
  cmake_parse_arguments(A "" "NAME;LIBRARY" "" ${ARGN})
  add_library(${A_NAME} INTERFACE)
  target_include_directories(${A_NAME} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${A_NAME} INTERFACE ${A_LIBRARY})
endfunction()

# cogmap_test(NAME name SOURCES ... DEPS ...): a gtest binary registered with ctest.
function(cogmap_test)
  if(NOT COGMAP_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_compile_options(${A_NAME} PRIVATE ${COGMAP_WARNINGS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  set_target_properties(${A_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${A_NAME} COMMAND ${A_NAME} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 600)
  endif()
  set_tests_properties(${A_NAME} PROPERTIES TIMEOUT ${A_TIMEOUT}
    ENVIRONMENT "COGMAP_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data;COGMAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};COGMAP_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
  if(A_LABELS)
    set_tests_properties(${A_NAME} PROPERTIES LABELS "${A_LABELS}")
  endif()
endfunction()

# cogmap_benchmark(NAME name SOURCES ... DEPS ...): a Google Benchmark binary in build/bin.
function(cogmap_benchmark)
  if(NOT COGMAP_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_compile_options(${A_NAME} PRIVATE ${COGMAP_WARNINGS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} benchmark::benchmark benchmark::benchmark_main)
endfunction()

# cogmap_executable(NAME name SOURCES ... DEPS ...): a program in build/bin.
function(cogmap_executable)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_compile_options(${A_NAME} PRIVATE ${COGMAP_WARNINGS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS})
endfunction()

# cogmap_proto(NAME target PROTOS a.proto ...): a static library of generated protobuf code.
# Generated files go to the build tree only.
function(cogmap_proto)
  cmake_parse_arguments(A "" "NAME" "PROTOS" ${ARGN})
  add_library(${A_NAME} STATIC ${A_PROTOS})
  target_link_libraries(${A_NAME} PUBLIC protobuf::libprotobuf)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/proto_gen)
  file(MAKE_DIRECTORY ${out})
  protobuf_generate(TARGET ${A_NAME} LANGUAGE cpp PROTOC_OUT_DIR ${out}
    IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/proto)
  target_include_directories(${A_NAME} PUBLIC ${out})
  set_target_properties(${A_NAME} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
