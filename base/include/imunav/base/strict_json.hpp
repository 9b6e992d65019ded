// Strict JSON for every reader of the project (dataset.json, configuration, calibration,
// scenario and sensor-preset files): parsing that rejects repeated keys, value descriptions and
// "did you mean" hints for messages, and a reader of one JSON object whose typed getters check
// ranges and whose unknown keys are errors.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace imunav::strict_json {

// Parses JSON text. Errors are InputError naming `source` and the line of the problem:
// syntax errors (nlohmann's message) and duplicate object keys (which nlohmann would otherwise
// resolve silently by keeping the last one).
nlohmann::json parse_json_text(const std::string& text, const std::string& source);

// Reads and parses a JSON file (InputError if it cannot be read).
nlohmann::json parse_json_file(const std::string& path);

// A short description of a JSON value for messages: 'string "abc"', 'number 1.5', 'array', ...
std::string describe(const nlohmann::json& j);

// Levenshtein distance, for "did you mean" hints on unknown keys.
std::size_t edit_distance(const std::string& a, const std::string& b);

// The first of `candidates` nearest to `key` by edit_distance(), if at most max_distance away;
// empty otherwise.
std::string closest_key(const std::string& key, const std::vector<std::string>& candidates, std::size_t max_distance);

// ---- ObjectReader ------------------------------------------------------------------------------
// Every error of the reader is an InputError "<file>: <key path>: <message>", e.g.
//   "drive.json: segments[3].turn.rate_deg_s: expected a number, got string \"fast\"".

// InputError(source, 0, path, "<path>: <message>") (the message alone when path is empty).
[[noreturn]] void fail(const std::string& source, const std::string& path, const std::string& message);
// Key paths for messages: "segments[3].turn".
std::string join_path(const std::string& path, const std::string& key);
std::string index_path(const std::string& path, std::size_t i);

// The range a number must lie in, each end open or closed; text(): "" (any), ">= 0", "> 0",
// "in [-90, 90]", "in [0, 1)".
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
  std::string text() const;
};
inline Bounds any() { return {}; }
inline Bounds non_negative() { return {0, std::numeric_limits<double>::infinity(), false, false}; }
inline Bounds positive() { return {0, std::numeric_limits<double>::infinity(), true, false}; }
inline Bounds closed(double lo, double hi) { return {lo, hi, false, false}; }
inline Bounds half_open(double lo, double hi) { return {lo, hi, false, true}; }

// One JSON object: typed getters mark keys as used; finish() rejects the keys nobody asked for.
class ObjectReader {
 public:
  // Throws unless j is an object.
  ObjectReader(const nlohmann::json& j, std::string source, std::string path);

  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }
  std::string key_path(const std::string& key) const { return join_path(path_, key); }
  bool has(const std::string& key) const { return j_.contains(key); }
  const nlohmann::json& object() const { return j_; }
  // The value (and marks the key used); nullptr when absent.
  const nlohmann::json* get(const std::string& key);
  void ignore(const std::string& key) { used_.insert(key); }

  std::optional<double> opt_number(const std::string& key, const Bounds& b = any());
  double number(const std::string& key, double def, const Bounds& b = any());
  double required_number(const std::string& key, const Bounds& b = any());
  std::optional<long> opt_integer(const std::string& key, const Bounds& b = any());
  bool boolean(const std::string& key, bool def);
  std::optional<std::string> opt_string(const std::string& key);
  // A string or an array of strings (free text such as "notes"), joined by newlines.
  std::optional<std::string> opt_text(const std::string& key);
  // One number (the same for x, y and z) or [x, y, z].
  std::optional<Eigen::Vector3d> opt_axes(const std::string& key, const Bounds& b = any());
  // Exactly [x, y, z].
  std::optional<Eigen::Vector3d> opt_vector3(const std::string& key, const Bounds& b = any());
  // [[a, b, c], [d, e, f], [g, h, i]] (rows).
  std::optional<Eigen::Matrix3d> opt_matrix3(const std::string& key);

  [[noreturn]] void fail_key(const std::string& key, const std::string& message) const {
    fail(source_, key_path(key), message);
  }
  // Unknown keys are errors (with a suggestion when one is close).
  void finish() const;
  // The same check up front, against a list of the known keys (so that a misspelt key is
  // reported before the checks that depend on it).
  void known_keys(const std::vector<std::string>& keys);

 private:
  const nlohmann::json& j_;
  std::string source_, path_;
  std::set<std::string> used_;
  std::vector<std::string> asked_;  // every key that was asked for (the known keys, for suggestions)
};

// j as a finite number within b; errors name source and path.
double read_number(const nlohmann::json& j, const std::string& source, const std::string& path, const Bounds& b);

}  // namespace imunav::strict_json
