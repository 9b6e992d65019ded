# File formats only: the dataset directory, configuration JSON, trajectory / map / calibration
# files, device logs (IMUnav logger, PX4 ULog, ROS 2 bags through libsqlite3, UBX, NMEA) and the one function that opens any input.
# GeographicLib places a ROS 2 Odometry reference on the GNSS fixes (io/src/ros2_reference.hpp).
file(GLOB IMUNAV_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_io STATIC ${IMUNAV_IO_SOURCES})
target_include_directories(imunav_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(imunav_io SYSTEM PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(imunav_io PUBLIC imunav_base nlohmann_json::nlohmann_json PRIVATE FastFloat::fast_float SQLite::SQLite3 ${GeographicLib_LIBRARIES} imunav_warnings)
