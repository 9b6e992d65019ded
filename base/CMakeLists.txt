# The shared vocabulary of every library around the core, with no file format: the dataset and
# its samples, the run configuration, the trajectory row, the input error, strict JSON parsing and
# atomic file writing (namespace imunav).
file(GLOB IMUNAV_BASE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(imunav_base STATIC ${IMUNAV_BASE_SOURCES})
target_include_directories(imunav_base PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(imunav_base PUBLIC imunav_fusion nlohmann_json::nlohmann_json PRIVATE imunav_warnings)
set_property(SOURCE src/version.cpp APPEND PROPERTY COMPILE_DEFINITIONS IMUNAV_VERSION="${PROJECT_VERSION}")
