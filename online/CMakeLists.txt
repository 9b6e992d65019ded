# The online engine: header-only (imunav_online, Eigen and the filter core only; no heap,
# exceptions or I/O) and its C API in float (imunav_online_c, one source). bench/mcu/run.sh
# cross-compiles the same two for the Cortex-M4F.
add_library(imunav_online INTERFACE)
target_include_directories(imunav_online INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(imunav_online INTERFACE imunav_fusion)

add_library(imunav_online_c STATIC src/imunav_online.cpp)
target_link_libraries(imunav_online_c PUBLIC imunav_online PRIVATE imunav_warnings)
set_target_properties(imunav_online_c PROPERTIES POSITION_INDEPENDENT_CODE ON)
