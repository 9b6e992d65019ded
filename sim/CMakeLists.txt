# The simulator: trajectories with exact kinematics, sensor error models and presets, scenarios;
# simulate() returns a dataset and writes nothing (io::write_dataset does).
file(GLOB IMUNAV_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_sim STATIC ${IMUNAV_SIM_SOURCES})
target_include_directories(imunav_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(imunav_sim PUBLIC imunav_earth imunav_base imunav_fusion PRIVATE imunav_warnings)
# The sensor presets of the simulator (configs/sensors).
set_property(SOURCE src/sensor_presets.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  IMUNAV_DEFAULT_SENSOR_DIR="${PROJECT_SOURCE_DIR}/configs/sensors")
