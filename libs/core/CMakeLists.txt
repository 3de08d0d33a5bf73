add_library(cogmap_core INTERFACE)
target_include_directories(cogmap_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cogmap_core INTERFACE Eigen3::Eigen)
