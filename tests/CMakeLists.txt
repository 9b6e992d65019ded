# One GoogleTest executable per folder: the library folders (fusion, base, earth, sim, io,
# analysis, engine, tuning; tests/<folder>/*.cpp -> <folder>_tests) and system/ (whole-pipeline
# runs: the CLI, real and simulated recordings through the engine). Every test is registered in
# CTest on its own (ctest -j runs them in parallel) and labelled with its folder (ctest -L io).
# Helpers shared between folders are in support/ (seed_each_test.cpp: every test starts from
# the same rand() state, as when CTest runs it alone); tests/fuzz, tests/data, tests/consumer are
# the libFuzzer targets, the test data and the installed-package consumer.
include(GoogleTest)
# Per-test timeout; the sanitizer build (scripts/sanitize.sh) runs 10-50x slower and raises it.
set(IMUNAV_TEST_TIMEOUT 900 CACHE STRING "CTest timeout of each GoogleTest test, seconds")
foreach(folder fusion online base earth sim io analysis engine tuning system)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    continue()
  endif()
  set(name ${folder}_tests)
  add_executable(${name} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/support/seed_each_test.cpp)
  # SQLite3: tests/support/ros2_bag_writer.hpp writes ROS 2 bags with the sqlite3 C API.
  target_link_libraries(${name} PRIVATE imunav_engine imunav_tuning imunav_sim imunav_online_c GTest::gtest_main SQLite::SQLite3 imunav_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    IMUNAV_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    IMUNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    IMUNAV_CLI="$<TARGET_FILE:imunav>")
  add_dependencies(${name} imunav)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${IMUNAV_TEST_TIMEOUT} LABELS ${folder})
endforeach()

# cmake --install into a temporary prefix, then a downstream project (tests/consumer) built with
# find_package(imunav) and linked with imunav::engine must build and run.
# The consumer is compiled with this build's CMAKE_CXX_FLAGS (a sanitizer build's static
# libraries need the sanitizer runtime at link time).
add_test(NAME install_consumer COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
  -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
  "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DPYTHON=$<$<TARGET_EXISTS:imunav_python>:${Python3_EXECUTABLE}>" -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300)

# The lab guides (examples/labs/<lab>/README.md): the lab's script runs on the bundled data through
# the imunav CLI (Debian's python3 with numpy and matplotlib), then its check.py compares every
# computed number with a physical range and with what the README states.
set(IMUNAV_LABS_PYTHON /usr/bin/python3 CACHE FILEPATH "python3 with numpy and matplotlib for the examples/labs tests")
foreach(lab gnss inertial)
  set(lab_dir ${PROJECT_SOURCE_DIR}/examples/labs/${lab})
  set(lab_out ${CMAKE_CURRENT_BINARY_DIR}/labs/${lab})
  add_test(NAME labs_${lab}_run COMMAND ${CMAKE_COMMAND} -E env IMUNAV_CLI=$<TARGET_FILE:imunav> MPLBACKEND=Agg
    ${IMUNAV_LABS_PYTHON} ${lab_dir}/${lab}_lab.py --out ${lab_out})
  add_test(NAME labs_${lab}_check COMMAND ${IMUNAV_LABS_PYTHON} ${lab_dir}/check.py ${lab_out})
  set_tests_properties(labs_${lab}_run PROPERTIES FIXTURES_SETUP labs_${lab} TIMEOUT 300)
  set_tests_properties(labs_${lab}_check PROPERTIES FIXTURES_REQUIRED labs_${lab} TIMEOUT 60)
endforeach()
