// Helpers shared by the device-log tests (io/imunav_log.cpp, nmea.cpp, ubx.cpp) and other tests that run the CLI: decode-report queries, running
// the imunav command line with its output in a log file, and the cells of a CSV line.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>

#include <imunav/io/decode_report.hpp>

namespace imunav::test {

// True when one reported message contains both a and b.
inline bool mentions(const io::DecodeReport& rep, const std::string& a, const std::string& b = "") {
  for (const auto& m : rep.messages)
    if (m.find(a) != std::string::npos && m.find(b) != std::string::npos) return true;
  return false;
}

inline std::string all_messages(const io::DecodeReport& rep) {
  std::string s;
  for (const auto& m : rep.messages) s += m + "\n";
  return s;
}

// Runs `imunav ARGS` with stdout and stderr in `log`; returns the exit code.
inline int run_cli(const std::string& args, const std::filesystem::path& log) {
  const std::string cmd = std::string("\"") + IMUNAV_CLI + "\" " + args + " > \"" + log.string() + "\" 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The cells of a CSV line as written (no quoting); a trailing comma is a last, empty cell.
inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> c;
  std::stringstream s(line);
  for (std::string x; std::getline(s, x, ',');) c.push_back(x);
  if (!line.empty() && line.back() == ',') c.push_back("");
  return c;
}

}  // namespace imunav::test
