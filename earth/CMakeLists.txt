# Earth models: WGS84 geodesy and local frames, normal gravity, the geomagnetic field (WMM).
file(GLOB IMUNAV_EARTH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_earth STATIC ${IMUNAV_EARTH_SOURCES})
target_include_directories(imunav_earth PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(imunav_earth SYSTEM PUBLIC ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(imunav_earth PUBLIC imunav_base ${GeographicLib_LIBRARIES} PRIVATE imunav_warnings)
# Where the shipped geomagnetic model files live (overridable at run time with IMUNAV_DATA_DIR);
# the fallback for an installed library whose source tree is gone: <install prefix>/share/imunav.
set_property(SOURCE src/data_dir.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  IMUNAV_DEFAULT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  IMUNAV_INSTALL_DATA_DIR="${CMAKE_INSTALL_PREFIX}/share/imunav")
# Converts NOAA's WMM.COF to GeographicLib's magnetic-model files (earth/data/magnetic).
add_executable(imunav_wmm_convert tools/wmm_cof_to_geographiclib.cpp)
target_link_libraries(imunav_wmm_convert PRIVATE imunav_earth imunav_warnings)
