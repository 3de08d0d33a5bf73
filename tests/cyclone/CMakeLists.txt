# Interoperability with an independent DDS implementation: Eclipse Cyclone DDS (Debian
# cyclonedds-dev + cyclonedds-tools). Its idlc generates C types from idl/cogmap.idl at build time;
# cogmap-cyclone-sub subscribes to every cogmap topic (docs/outside-tools.md). Skipped when
# Cyclone is not installed.
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(STATUS "Cyclone DDS not found: tests/cyclone (DDS interoperability) skipped")
  return()
endif()
find_package(ZLIB REQUIRED)
# Debian's package exports no idlc target: the compiler is /usr/bin/idlc (cyclonedds-tools).
find_program(CYCLONE_IDLC idlc)
if(NOT CYCLONE_IDLC)
  message(STATUS "idlc (cyclonedds-tools) not found: tests/cyclone skipped")
  return()
endif()

# idlc's default extensibility is final today but may become appendable (XCDR2): Fast DDS 2.9
# writes final types as plain CDR (XCDR1), so pin it.
set(CYCLONE_GEN ${CMAKE_CURRENT_BINARY_DIR}/idlc)
add_custom_command(OUTPUT ${CYCLONE_GEN}/cogmap.c ${CYCLONE_GEN}/cogmap.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CYCLONE_GEN}
  COMMAND ${CYCLONE_IDLC} -x final -o ${CYCLONE_GEN} ${CMAKE_SOURCE_DIR}/idl/cogmap.idl
  DEPENDS ${CMAKE_SOURCE_DIR}/idl/cogmap.idl ${CYCLONE_IDLC}
  COMMENT "idlc (Cyclone DDS) cogmap.idl")
add_library(cogmap_cyclone_types STATIC ${CYCLONE_GEN}/cogmap.c)
target_include_directories(cogmap_cyclone_types PUBLIC ${CYCLONE_GEN})
target_link_libraries(cogmap_cyclone_types PUBLIC CycloneDDS::ddsc)

add_executable(cogmap-cyclone-sub cyclone_sub.c)
set_target_properties(cogmap-cyclone-sub PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_compile_options(cogmap-cyclone-sub PRIVATE -Wall -Wextra -Werror)
target_link_libraries(cogmap-cyclone-sub PRIVATE cogmap_cyclone_types ZLIB::ZLIB m)

# A short synthetic run of the whole pipeline with the Cyclone subscriber, `cogmap topics` and
# `cogmap echo` (human and --json) listening.
if(TARGET cogmap AND TARGET cogmap-synth AND TARGET cogmap-vo AND TARGET cogmap-localview
   AND TARGET cogmap-hd AND TARGET cogmap-grid AND TARGET cogmap-dg AND TARGET cogmap-expmap
   AND TARGET cogmap-player)
  add_test(NAME cyclone_interop_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_interop.sh
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(cyclone_interop_test PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77
    LABELS "multiprocess;interop"
    ENVIRONMENT "COGMAP_SOURCE_DIR=${CMAKE_SOURCE_DIR};COGMAP_BIN_DIR=${CMAKE_BINARY_DIR}/bin;COGMAP_CYCLONE_SUB=$<TARGET_FILE:cogmap-cyclone-sub>")
endif()
