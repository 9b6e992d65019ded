# CMake toolchain file: the GNU Arm Embedded toolchain (arm-none-eabi-gcc, newlib nano) for a
# Cortex-M4F with its single-precision FPU (STM32F4), hard-float calling convention.
#   cmake -S examples/stm32f446 -B build-fw -DCMAKE_TOOLCHAIN_FILE=examples/stm32f446/arm-none-eabi.cmake
# ARM_TOOLCHAIN_DIR: where the tools are, when not on PATH (e.g. /opt/gcc-arm-none-eabi/bin).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(ARM_TOOLCHAIN_DIR "" CACHE PATH "Directory of the arm-none-eabi tools (empty: PATH)")
set(_prefix "arm-none-eabi-")
if(ARM_TOOLCHAIN_DIR)
  set(_prefix "${ARM_TOOLCHAIN_DIR}/arm-none-eabi-")
endif()
set(CMAKE_C_COMPILER "${_prefix}gcc")
set(CMAKE_CXX_COMPILER "${_prefix}g++")
set(CMAKE_ASM_COMPILER "${_prefix}gcc")
set(CMAKE_OBJCOPY "${_prefix}objcopy" CACHE FILEPATH "objcopy")
set(CMAKE_SIZE "${_prefix}size" CACHE FILEPATH "size")

# The compiler checks build a static library: a test executable would need this project's
# start-up code and linker script.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Cortex-M4, Thumb-2, FPv4-SP with the hard-float ABI (floats passed in FPU registers).
set(_arch "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
set(CMAKE_C_FLAGS_INIT "${_arch}")
set(CMAKE_CXX_FLAGS_INIT "${_arch}")
set(CMAKE_ASM_FLAGS_INIT "${_arch}")
# newlib nano; no crt0 (startup.c is the entry).
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_arch} --specs=nano.specs -nostartfiles")

# Headers and libraries of the target only; programs of the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
