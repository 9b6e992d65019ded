// A fast reader for numeric CSV tables (the dataset files, trajectory.csv).
//
// Rules (docs/dataset-format.md):
//  - The first line is the header row; columns are found by name, in any order.
//    Header names are trimmed of spaces/tabs and of surrounding double quotes; a UTF-8 BOM is skipped.
//  - Cells are separated by ','; every data row must have as many cells as the header.
//  - A cell is trimmed of spaces/tabs. An empty cell means "no value" and reads as NaN.
//    Anything else must be a complete decimal number (fast_float; optional sign, fraction and
//    exponent). Trailing garbage, "nan"/"inf" text and values that overflow to infinity are errors.
//  - "\n" and "\r\n" line endings; a final newline is optional; blank lines at the end are ignored.
//    Blank lines between data rows are skipped and counted (blank_lines_skipped).
//  - Every error is an InputError naming file, line and column, e.g.
//    "imu.csv:17: column 'gx': not a number: 'abc'".
//
// The whole file is read into memory and parsed in place: no per-cell allocation.
// Only the requested (required + optional) columns are parsed; other columns are listed in
// ignored_columns and their cells are not looked at.
#pragma once

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

struct CsvOptions {
  // An empty cell in a required column is an error ("empty cell"); set false to read it as NaN.
  bool required_must_have_values = true;
};

class CsvTable {
 public:
  std::string path;                         // file name used in messages
  std::vector<std::string> header;          // every column of the file, in file order
  std::vector<std::string> ignored_columns; // columns of the file that were not requested
  std::vector<std::size_t> line;            // 1-based source line of each data row
  std::size_t blank_lines_skipped = 0;      // blank lines between rows (trailing ones not counted)
  std::size_t first_blank_line = 0;         // line of the first counted blank line, 0 if none

  std::size_t rows() const noexcept { return line.size(); }

  // True if the column was requested and is present in the file.
  bool has(std::string_view name) const noexcept { return find(name) != nullptr; }
  // The column's values (NaN for empty cells); nullptr if not requested or not in the file.
  const std::vector<double>* find(std::string_view name) const noexcept;
  // As find(), but throws std::out_of_range for a column that was not read (a programming error).
  const std::vector<double>& col(std::string_view name) const;
  // Names of the columns that were read (required ones first, then optional ones present).
  const std::vector<std::string>& columns() const noexcept { return names_; }

  // An InputError at the given data row and column: "<path>:<line of row>: column '<c>': <message>".
  InputError error(std::size_t row, std::string_view column, const std::string& message) const;

  // Used by the parser.
  std::vector<std::string> names_;
  std::vector<std::vector<double>> data_;
};

// Reads a CSV file (see the rules above). Throws InputError if the file cannot be read, a required
// column is missing, a column name repeats, or any cell or row is malformed.
CsvTable read_csv(const std::string& path, const std::vector<std::string>& required,
                  const std::vector<std::string>& optional = {}, const CsvOptions& options = {});

// As read_csv(), on text already in memory; `path` is only used in messages.
CsvTable parse_csv(std::string_view text, const std::string& path,
                   const std::vector<std::string>& required,
                   const std::vector<std::string>& optional = {}, const CsvOptions& options = {});

// Shortest text that reads back as the same double (for messages).
std::string format_number(double v);

}  // namespace imunav::io
