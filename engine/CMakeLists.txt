# Runs the filter over a whole dataset: alignment, stream merging, output epochs, summary.
file(GLOB IMUNAV_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_engine STATIC ${IMUNAV_ENGINE_SOURCES})
target_include_directories(imunav_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)  # engine/batch.cpp: one fuse per thread
target_link_libraries(imunav_engine PUBLIC imunav_analysis imunav_io imunav_earth imunav_online imunav_fusion Threads::Threads PRIVATE imunav_warnings)
