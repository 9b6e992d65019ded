# cmake --install: headers, static libraries, the earth/data files, the imunav CMake package
# and (python/CMakeLists.txt) the Python module
# (imunavConfig.cmake, imunavTargets.cmake with the imunav:: targets).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(IMUNAV_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/imunav")
set(IMUNAV_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/imunav")

set(_imunav_targets imunav_fusion imunav_online imunav_online_c imunav_base imunav_earth imunav_sim imunav_io imunav_analysis imunav_engine
  imunav_models imunav_warnings)
set(IMUNAV_INSTALL_TUNING OFF)
if(TARGET imunav_tuning)
  list(APPEND _imunav_targets imunav_tuning)
  set(IMUNAV_INSTALL_TUNING ON)
endif()
# Namespaced names for consumers: imunav::fusion, imunav::engine, ...
foreach(t ${_imunav_targets})
  string(REPLACE "imunav_" "" _short ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${_short})
endforeach()
install(TARGETS ${_imunav_targets} EXPORT imunavTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

foreach(dir fusion online base earth sim io analysis engine)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
if(IMUNAV_INSTALL_TUNING)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/tuning/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/earth/data/ DESTINATION ${IMUNAV_INSTALL_DATADIR})

install(EXPORT imunavTargets NAMESPACE imunav:: DESTINATION ${IMUNAV_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/imunavConfig.cmake.in
  ${PROJECT_BINARY_DIR}/imunavConfig.cmake
  INSTALL_DESTINATION ${IMUNAV_INSTALL_CMAKEDIR}
  PATH_VARS IMUNAV_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/imunavConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/imunavConfig.cmake ${PROJECT_BINARY_DIR}/imunavConfigVersion.cmake
  DESTINATION ${IMUNAV_INSTALL_CMAKEDIR})
# GeographicLib's Find module (it has no package config), next to imunavConfig.cmake.
find_file(IMUNAV_FIND_GEOGRAPHICLIB FindGeographicLib.cmake PATHS ${CMAKE_MODULE_PATH} NO_DEFAULT_PATH)
if(IMUNAV_FIND_GEOGRAPHICLIB)
  install(FILES ${IMUNAV_FIND_GEOGRAPHICLIB} DESTINATION ${IMUNAV_INSTALL_CMAKEDIR})
endif()
