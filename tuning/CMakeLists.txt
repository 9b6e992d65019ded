# Noise tuning (Ceres), sensor calibration (six-position accelerometer, magnetometer ellipsoid);
# Allan deviation is analysis/'s. Library code never exits; the CLI (apps/cmd_tune.cpp,
# cmd_calibrate.cpp) parses and reports.
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)
file(GLOB IMUNAV_TUNING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_tuning STATIC ${IMUNAV_TUNING_SOURCES})
target_include_directories(imunav_tuning PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(imunav_tuning PUBLIC imunav_engine PRIVATE Ceres::ceres Threads::Threads imunav_warnings)
