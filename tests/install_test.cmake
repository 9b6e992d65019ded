# CTest script: install the build tree into a temporary prefix, build tests/consumer against it
# with find_package(imunav), run it and check its output.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... [-DCXX_FLAGS=...] -P install_test.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}"
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
foreach(f lib/cmake/imunav/imunavConfig.cmake lib/cmake/imunav/imunavTargets.cmake
          include/imunav/engine/insfilter_marg.hpp include/imunav/fusion/filter.hpp
          share/imunav/magnetic/wmm2025.wmm)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "not installed: ${f}")
  endif()
endforeach()
# The Python module (when the build has one): installed into the prefix and importable from there.
if(PYTHON)
  file(GLOB py_init "${prefix}/lib/*/*/imunav/__init__.py")
  file(GLOB py_ext "${prefix}/lib/*/*/imunav/_imunav*.so")
  if(NOT py_init OR NOT py_ext)
    message(FATAL_ERROR "the Python module was not installed under ${prefix}/lib")
  endif()
  get_filename_component(py_pkg "${py_init}" DIRECTORY)
  get_filename_component(py_site "${py_pkg}" DIRECTORY)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${py_site}" PYTHONDONTWRITEBYTECODE=1
    "${PYTHON}" -c "import imunav; print(imunav.__file__); print(len(imunav.trajectory_columns(False)))"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "^${py_pkg}/__init__.py")
    message(FATAL_ERROR "importing the installed Python module failed (${rc}):\n${out}\n${err}")
  endif()
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/consumer" -B "${WORK_DIR}/build"
  -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}" "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build "${WORK_DIR}/build"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed:\n${out}\n${err}")
endif()
execute_process(COMMAND "${WORK_DIR}/build/consumer" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}")
if(NOT rc EQUAL 0 OR NOT out MATCHES "states 22, gps residuals 3, field [0-9.]+ uT\nconsumer: ok")
  message(FATAL_ERROR "consumer failed (${rc}):\n${out}\n${err}")
endif()
