// imunav: command-line front end. Library errors become messages and exit codes here.
#include <cstdio>
#include <exception>
#include <string>

#include "commands.hpp"
#include "imunav/base/temp_files.hpp"
#include "imunav/base/version.hpp"

int main(int argc, char** argv) {
  using namespace imunav::cli;
  CLI::App app{"imunav: IMU / magnetometer / GNSS fusion with a 22-state error-state Kalman filter"};
  app.set_version_flag("--version", std::string("imunav ") + imunav::version());
  app.require_subcommand(1);
  Commands commands;
  add_fuse_command(app, commands);
  add_stateinfo_command(app, commands);
  add_evaluate_command(app, commands);
  add_config_command(app, commands);
  add_decode_command(app, commands);
  add_simulate_command(app, commands);
  add_tune_command(app, commands);
  add_calibrate_command(app, commands);
  add_allan_command(app, commands);
  add_batch_command(app, commands);
  add_report_command(app, commands);

  CLI11_PARSE(app, argc, argv);
  imunav::install_temp_file_cleanup();  // an interrupted run leaves no *.tmp behind
  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "imunav: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
