# Example programs using imunav as a library.
add_executable(imunav_example_matlab_loop matlab-loop/main.cpp)
target_link_libraries(imunav_example_matlab_loop PRIVATE imunav_engine imunav_warnings)
target_compile_definitions(imunav_example_matlab_loop PRIVATE
  IMUNAV_EXAMPLES_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# The STM32F446 firmware example (stm32f446/): cross-built by its own CMake project with the
# arm-none-eabi toolchain in a separate cmake run (this build's compiler is the host's), then
# checked for heap use, double-precision soft float and its flash / static RAM budget. Skipped
# when the cross toolchain is not installed.
if(IMUNAV_BUILD_TESTS)
  # The top level enables testing only after this directory has been read (before tests/), and
  # a directory's tests are written only if testing is enabled in it.
  enable_testing()
  add_test(NAME Examples.Stm32f446FirmwareBuilds
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/stm32f446/build_check.sh ${CMAKE_CURRENT_BINARY_DIR}/stm32f446-fw)
  set_tests_properties(Examples.Stm32f446FirmwareBuilds PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
