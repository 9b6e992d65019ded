# libFuzzer targets fuzz_<name> (clang only), built by scripts/fuzz.sh into build-fuzz with
#   -DIMUNAV_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ and ASan + UBSan + fuzzer coverage for the whole
# project (CMAKE_CXX_FLAGS). The entry functions are in fuzz_entries.hpp; the saved crashers in
# tests/data/fuzz-regressions/<name>/ are replayed by tests/io/fuzz_regressions.cpp.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IMUNAV_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
foreach(name imunav_bin ubx nmea csv config ulog phone ros2)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE imunav_io)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
