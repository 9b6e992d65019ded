// The exception types of the library's edges: InputError for bad input (datasets, configuration,
// trajectories), OutputError for an output that was refused (it would replace a user's files) or
// could not be written. Library code never exits: it throws, and the application prints what()
// and turns the type into an exit code.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

namespace imunav {

// How the offending field is named in what().
enum class FieldKind {
  none,    // the field is not printed as a prefix (the message names it, or there is none)
  column,  // "column 'gx': "
  key,     // "key 'gnss.min_fix': "
};

// what() is "<file>[:<line>]: [column 'x': | key 'x': ]<message>", e.g.
//   "data/imu.csv:17: column 'gx': not a number: 'abc'"
//   "config.json: key 'gnss.min_fix': expected an integer, got string \"3\""
//   "config.json: unknown key 'gnss.positon_noise_scale' (did you mean 'gnss.position_noise_scale'?)"
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::size_t line, std::string field, std::string message,
             FieldKind kind = FieldKind::column);

  const std::string& file() const noexcept { return file_; }        // path as given by the caller
  std::size_t line() const noexcept { return line_; }               // 1-based; 0 if not applicable
  const std::string& field() const noexcept { return field_; }      // column or key; empty if none
  const std::string& message() const noexcept { return message_; }  // what() without the location
  FieldKind kind() const noexcept { return kind_; }

  static std::string format(const std::string& file, std::size_t line, const std::string& field,
                            const std::string& message, FieldKind kind);

 private:
  std::string file_;
  std::size_t line_;
  std::string field_;
  std::string message_;
  FieldKind kind_;
};

// what() is "<path>: <message>", e.g. "out/run: holds a dataset (imu.csv, gnss.csv); pass --force
// to write into it anyway".
class OutputError : public std::runtime_error {
 public:
  OutputError(std::string path, const std::string& message)
      : std::runtime_error(path + ": " + message), path_(std::move(path)) {}
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace imunav
