// imunav: command-line front end. Library errors become messages and exit codes here.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "imunav/base/error.hpp"
#include "imunav/base/exit_codes.hpp"
#include "imunav/base/temp_files.hpp"
#include "imunav/base/version.hpp"

namespace imunav::cli {
namespace {
std::string& stored_command_line() {
  static std::string s;
  return s;
}
}  // namespace

const std::string& command_line() { return stored_command_line(); }

void set_command_line(int argc, const char* const* argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                         "0123456789-_./=:,+@%") == std::string::npos;
    std::string q = "'";
    for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    s += (i ? " " : "") + (plain ? a : q + "'");
  }
  stored_command_line() = s;
}

}  // namespace imunav::cli

int main(int argc, char** argv) {
  using namespace imunav::cli;
  namespace exit_code = imunav::exit_code;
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
  add_online_command(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints the help, the version or the usage error
    return rc == 0 ? exit_code::kOk : exit_code::kUsage;
  }
  imunav::install_temp_file_cleanup();  // an interrupted run leaves no *.tmp behind
  set_command_line(argc, argv);
  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const imunav::InputError& e) {
    std::fprintf(stderr, "imunav: error: %s\n", e.what());
    return exit_code::kInputError;
  } catch (const imunav::OutputError& e) {
    std::fprintf(stderr, "imunav: error: %s\n", e.what());
    return exit_code::kOutputError;
  } catch (const std::invalid_argument& e) {  // options that do not fit together or the input
    std::fprintf(stderr, "imunav: error: %s\n", e.what());
    return exit_code::kUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "imunav: error: %s\n", e.what());
    return exit_code::kInternal;
  }
  return exit_code::kOk;
}
