# The filter core: header-only, Eigen only, templated on the scalar type.
add_library(imunav_fusion INTERFACE)
target_include_directories(imunav_fusion INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(imunav_fusion INTERFACE Eigen3::Eigen)
target_compile_features(imunav_fusion INTERFACE cxx_std_17)
if(IMUNAV_NATIVE)  # consumers must compile the headers with the same Eigen alignment (CMakeLists.txt)
  target_compile_options(imunav_fusion INTERFACE ${IMUNAV_NATIVE_FLAGS})
endif()
