# The imunav command-line tool: one cmd_*.cpp per subcommand (see commands.hpp).
file(GLOB IMUNAV_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(imunav ${IMUNAV_CLI_SOURCES})
target_link_libraries(imunav PRIVATE imunav_engine imunav_tuning imunav_sim CLI11::CLI11 imunav_warnings)
