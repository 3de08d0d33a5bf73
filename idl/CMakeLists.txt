# Generated at build time into the build tree only; regenerated when the IDL changes.
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(IDL_SRC ${CMAKE_CURRENT_SOURCE_DIR}/cogmap.idl)
set(IDL_GEN ${IDL_OUT}/cogmap.cxx ${IDL_OUT}/cogmap.h ${IDL_OUT}/cogmapPubSubTypes.cxx
  ${IDL_OUT}/cogmapPubSubTypes.h)
add_custom_command(OUTPUT ${IDL_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${IDL_OUT}
  COMMAND ${FASTDDSGEN} -cs -replace -d ${IDL_OUT} ${IDL_SRC}
  DEPENDS ${IDL_SRC}
  COMMENT "fastddsgen cogmap.idl")
add_library(cogmap_idl STATIC ${IDL_OUT}/cogmap.cxx ${IDL_OUT}/cogmapPubSubTypes.cxx)
target_include_directories(cogmap_idl PUBLIC ${IDL_OUT})
target_link_libraries(cogmap_idl PUBLIC fastrtps fastcdr)
set_target_properties(cogmap_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
