# The Python module `imunav` (python/, pybind11 from Debian). Built by default when pybind11 and
# the Python 3 development files are found; IMUNAV_BUILD_PYTHON=OFF skips it.
# The interpreter is Debian's /usr/bin/python3 unless Python3_EXECUTABLE says otherwise (a pyenv
# python would build a module for another ABI and lack the Debian numpy / dask packages).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the imunav module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(_imunav_python_default ON)
else()
  set(_imunav_python_default OFF)
endif()
option(IMUNAV_BUILD_PYTHON "Build the Python module imunav (python/, needs pybind11-dev python3-dev python3-numpy)"
  ${_imunav_python_default})
if(IMUNAV_BUILD_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "IMUNAV_BUILD_PYTHON: pybind11 or the Python 3 development files were not found "
                        "(apt-get install pybind11-dev python3-dev python3-numpy)")
  endif()
  add_subdirectory(python)
endif()
