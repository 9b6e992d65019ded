# IMUnav logger firmware example for the STM32F446: the online engine's C API fed by sensor
# callbacks. A standalone cross build (not part of the host build):
#   cmake -S examples/stm32f446 -B build-fw -DCMAKE_TOOLCHAIN_FILE=examples/stm32f446/arm-none-eabi.cmake
#   cmake --build build-fw
# gives build-fw/imunav_fw.elf (and .bin, .map), and prints its size.
cmake_minimum_required(VERSION 3.18)

# The toolchain file: this folder's by default. CMake looks for a relative path in the build
# directory only (it runs there), so one relative to where cmake was started, as in the command
# above, is made absolute here.
if(NOT CMAKE_TOOLCHAIN_FILE)
  set(CMAKE_TOOLCHAIN_FILE "${CMAKE_CURRENT_SOURCE_DIR}/arm-none-eabi.cmake" CACHE FILEPATH "The CMake toolchain file")
elseif(NOT IS_ABSOLUTE "${CMAKE_TOOLCHAIN_FILE}" AND NOT EXISTS "${CMAKE_BINARY_DIR}/${CMAKE_TOOLCHAIN_FILE}"
       AND EXISTS "$ENV{PWD}/${CMAKE_TOOLCHAIN_FILE}")
  get_filename_component(_toolchain "$ENV{PWD}/${CMAKE_TOOLCHAIN_FILE}" ABSOLUTE)
  set(CMAKE_TOOLCHAIN_FILE "${_toolchain}" CACHE FILEPATH "The CMake toolchain file" FORCE)
endif()

project(imunav_fw LANGUAGES C CXX)

if(NOT CMAKE_C_COMPILER_ID STREQUAL "GNU" OR NOT CMAKE_C_COMPILER MATCHES "arm-none-eabi")
  message(FATAL_ERROR "imunav_fw is firmware: configure it with "
                      "-DCMAKE_TOOLCHAIN_FILE=${CMAKE_CURRENT_SOURCE_DIR}/arm-none-eabi.cmake")
endif()

get_filename_component(_repo "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(IMUNAV_SOURCE_DIR "${_repo}" CACHE PATH "The imunav repository (online/ and fusion/ are used)")
set(EIGEN3_INCLUDE_DIR "/usr/include/eigen3" CACHE PATH "Eigen 3.4 headers (header only)")
foreach(_f online/src/imunav_online.cpp online/include/imunav/online/imunav_online.h fusion/include)
  if(NOT EXISTS "${IMUNAV_SOURCE_DIR}/${_f}")
    message(FATAL_ERROR "IMUNAV_SOURCE_DIR=${IMUNAV_SOURCE_DIR}: no ${_f}")
  endif()
endforeach()
if(NOT EXISTS "${EIGEN3_INCLUDE_DIR}/Eigen/Core")
  message(FATAL_ERROR "EIGEN3_INCLUDE_DIR=${EIGEN3_INCLUDE_DIR}: no Eigen/Core")
endif()

add_executable(imunav_fw
  startup.c
  main.c
  board.c
  sensors.c
  gnss.c
  syscalls.c
  ${IMUNAV_SOURCE_DIR}/online/src/imunav_online.cpp)
set_target_properties(imunav_fw PROPERTIES
  SUFFIX ".elf"
  C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_include_directories(imunav_fw PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}
  ${IMUNAV_SOURCE_DIR}/online/include
  ${IMUNAV_SOURCE_DIR}/fusion/include)
target_include_directories(imunav_fw SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})

# The flags of the Cortex-M4 bench (bench/mcu/run.sh). No double anywhere: the FPU is single
# precision and a double would run in software (-Werror=double-promotion catches the implicit ones).
target_compile_options(imunav_fw PRIVATE
  -O2 -g -ffunction-sections -fdata-sections
  -Wall -Wextra -Wdouble-promotion -Werror=double-promotion
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit>)
# The engine without heap, assertions or SIMD packets (the M4 has none; no over-alignment).
target_compile_definitions(imunav_fw PRIVATE
  $<$<COMPILE_LANGUAGE:CXX>:EIGEN_NO_MALLOC EIGEN_NO_DEBUG EIGEN_DONT_VECTORIZE EIGEN_MAX_STATIC_ALIGN_BYTES=0 NDEBUG>)

set(_ld "${CMAKE_CURRENT_SOURCE_DIR}/stm32f446.ld")
target_link_options(imunav_fw PRIVATE
  -T${_ld} -Wl,--gc-sections -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/imunav_fw.map -Wl,--print-memory-usage)
set_target_properties(imunav_fw PROPERTIES LINK_DEPENDS ${_ld})
target_link_libraries(imunav_fw PRIVATE m)

add_custom_command(TARGET imunav_fw POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:imunav_fw> ${CMAKE_CURRENT_BINARY_DIR}/imunav_fw.bin
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:imunav_fw>
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/imunav_fw.bin
  COMMENT "imunav_fw.bin; sizes of imunav_fw.elf"
  VERBATIM)
