# The Python module: python/src/*.cpp -> imunav/_imunav*.so next to the pure-Python package
# python/imunav/*.py, both in ${CMAKE_CURRENT_BINARY_DIR} (PYTHONPATH for `import imunav`).
# The static libraries are linked into a shared object, so they are built position independent.
set_target_properties(imunav_base imunav_earth imunav_sim imunav_io imunav_analysis imunav_engine imunav_tuning PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(IMUNAV_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} CACHE INTERNAL "PYTHONPATH of the built imunav module")
file(GLOB IMUNAV_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(imunav_python MODULE NO_EXTRAS ${IMUNAV_PY_SOURCES})
set_target_properties(imunav_python PROPERTIES OUTPUT_NAME _imunav
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/imunav)
target_link_libraries(imunav_python PRIVATE imunav_engine imunav_tuning imunav_sim imunav_warnings)

# The pure-Python part, copied at build time (edits are picked up by a rebuild).
file(GLOB IMUNAV_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/imunav/*.py)
set(_copied)
foreach(f ${IMUNAV_PY_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/imunav/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${CMAKE_CURRENT_BINARY_DIR}/imunav/${name}
    DEPENDS ${f} COMMENT "imunav python: ${name}")
  list(APPEND _copied ${CMAKE_CURRENT_BINARY_DIR}/imunav/${name})
endforeach()
add_custom_target(imunav_python_package ALL DEPENDS ${_copied})
add_dependencies(imunav_python imunav_python_package)

# cmake --install: the package into a site directory of the prefix (Debian's python3 reads
# <prefix>/lib/python3.X/dist-packages; set IMUNAV_PYTHON_INSTALL_DIR for another layout).
set(IMUNAV_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where cmake --install puts the Python package imunav (relative to the prefix)")
install(TARGETS imunav_python LIBRARY DESTINATION ${IMUNAV_PYTHON_INSTALL_DIR}/imunav)
install(FILES ${IMUNAV_PY_FILES} DESTINATION ${IMUNAV_PYTHON_INSTALL_DIR}/imunav)

# pytest suite: one CTest test per python/tests/test_*.py (python_<name>), run with the built
# module and CLI (the comparisons run `imunav fuse`).
if(IMUNAV_BUILD_TESTS)
  file(GLOB IMUNAV_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${IMUNAV_PY_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python_${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python_${name} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};IMUNAV_CLI=$<TARGET_FILE:imunav>;IMUNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
  endforeach()
endif()
