cmake_minimum_required(VERSION 3.18)
project(imunav VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(IMUNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(IMUNAV_WERROR "Treat warnings as errors" OFF)
option(IMUNAV_BUILD_BENCH "Build the benchmarks (bench/, needs Google Benchmark)" ON)

# -march=native: the SIMD width of the build machine for Eigen and the covariance kernels
# (fusion/propagation.hpp). It changes Eigen's alignment of fixed-size objects, so it applies to
# every target, and imunav::fusion passes it on to consumers (an installed imunav must be used
# on a machine of the same kind; configure with -DIMUNAV_NATIVE=OFF for portable binaries).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native IMUNAV_HAVE_MARCH_NATIVE)
option(IMUNAV_NATIVE "Optimise for the build machine's CPU (-march=native)" ${IMUNAV_HAVE_MARCH_NATIVE})
set(IMUNAV_NATIVE_FLAGS -march=native)
# GCC 12's AVX-512 intrinsics draw false -Wmaybe-uninitialized warnings (GCC bug 105593, fixed
# in 13) from Eigen's packets; AVX-512 is worth keeping (the covariance rows run faster with it).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND IMUNAV_NATIVE_FLAGS -Wno-maybe-uninitialized)
endif()
if(IMUNAV_NATIVE)
  add_compile_options(${IMUNAV_NATIVE_FLAGS})
endif()

# Warnings for our own targets (added per target through imunav_warnings).
add_library(imunav_warnings INTERFACE)
target_compile_options(imunav_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter
  $<$<BOOL:${IMUNAV_WERROR}>:-Werror>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(FastFloat REQUIRED)
# Debian's libsqlite3: the .db3 files of ROS 2 bags (io/src/ros2_bag.cpp).
find_package(SQLite3 REQUIRED)

# Libraries in dependency order (docs/architecture.md): each uses only those above it.
add_subdirectory(fusion)
add_subdirectory(online)
add_subdirectory(base)
add_subdirectory(earth)
add_subdirectory(sim)
add_subdirectory(io)
add_subdirectory(analysis)
add_subdirectory(engine)
add_subdirectory(tuning)
# The names of release 0.1 (imunav_models: the earth models and the simulator), kept for one release.
add_library(imunav_models INTERFACE)
target_link_libraries(imunav_models INTERFACE imunav_earth imunav_sim)
add_subdirectory(apps)
add_subdirectory(examples)
include(cmake/imunavInstall.cmake)

option(IMUNAV_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; scripts/fuzz.sh)" OFF)
if(IMUNAV_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(IMUNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(IMUNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Python module (python/): after the tests so that its pytest suite is registered in CTest.
include(cmake/imunavPython.cmake)
