# Looking at results: errors against a reference, the HTML report and its SVG plots, Allan
# deviation of static recordings. Reads files and datasets; runs no filter.
file(GLOB IMUNAV_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_analysis STATIC ${IMUNAV_ANALYSIS_SOURCES})
target_include_directories(imunav_analysis PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(imunav_analysis PUBLIC imunav_io imunav_earth imunav_fusion PRIVATE imunav_warnings)
