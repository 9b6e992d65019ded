# Host benchmarks (Google Benchmark) and the Cortex-M4F bench (mcu/, its own cross build).
#   build-bench/bench/imunav_bench                 every host benchmark (README.md)
#   bench/mcu/run.sh [--json]                      the MCU figures (needs gcc-arm-none-eabi, qemu-system-arm)
#   bench/ab.sh FILTER BIN BIN...                  builds side by side, fastest of alternating runs
find_package(benchmark REQUIRED)

add_executable(imunav_bench bench_filter.cpp bench_log.cpp drive_log.cpp)
target_link_libraries(imunav_bench PRIVATE imunav_engine imunav_sim benchmark::benchmark_main imunav_warnings)
# The generated one-hour drive is cached here (override at run time with IMUNAV_BENCH_CACHE).
target_compile_definitions(imunav_bench PRIVATE IMUNAV_BENCH_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}/cache")

# The MCU targets, checked when the cross toolchain and QEMU are installed (skipped otherwise).
if(IMUNAV_BUILD_TESTS)
  add_test(NAME Bench.McuTargets
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcu/check_targets.sh ${CMAKE_CURRENT_BINARY_DIR}/mcu)
  set_tests_properties(Bench.McuTargets PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  # The online engine replayed on the Cortex-M4 (C API, float) against the host's float run: a
  # walk with u-blox fixes at 4 Hz (100 Hz IMU) and a logger .BIN at the logger's rates (400 Hz
  # IMU, 100 Hz magnetometer, 16 fixes). Each in its own build folder (ctest -j). A recording
  # without GNSS is not checked here: its free inertial drift grows the last-bit differences of
  # the two libms past the 0.05 m target (docs/performance.md).
  foreach(replay rtk-walk logger/IMUDATA-chuzePoByte.BIN)
    string(REGEX REPLACE "[^A-Za-z0-9]" "_" tag ${replay})
    add_test(NAME Bench.McuReplay.${tag}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcu/check_targets.sh ${CMAKE_CURRENT_BINARY_DIR}/mcu-replay-${tag}
                     ${PROJECT_SOURCE_DIR}/examples/${replay} $<TARGET_FILE:imunav>)
    set_tests_properties(Bench.McuReplay.${tag} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  endforeach()
  # bench/ab.sh on this build under two names: one line per binary with its fastest time; a
  # missing binary is refused.
  add_test(NAME Bench.AbScriptCompares
           COMMAND ${CMAKE_COMMAND} -E env ROUNDS=2 MIN_TIME=0.01
                   ${CMAKE_CURRENT_SOURCE_DIR}/ab.sh "BM_FuseMag<float>" $<TARGET_FILE:imunav_bench>
                   $<TARGET_FILE_DIR:imunav_bench>/../bench/imunav_bench)
  set_tests_properties(Bench.AbScriptCompares PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION
                       "bench/imunav_bench BM_FuseMag<float> [0-9.]+ ns\n.*bench/imunav_bench BM_FuseMag<float> [0-9.]+ ns")
  add_test(NAME Bench.AbScriptRefusesAMissingBinary
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ab.sh "BM_FuseMag<float>" ${CMAKE_CURRENT_BINARY_DIR}/no-such-binary)
  set_tests_properties(Bench.AbScriptRefusesAMissingBinary PROPERTIES TIMEOUT 60 WILL_FAIL TRUE)
endif()
