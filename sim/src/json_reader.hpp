// Private: strict reading of the simulator's JSON files (scenarios, sensor presets).
// Every error is an imunav::InputError "<file>: <key path>: <message>", e.g.
//   "drive.json: segments[3].turn.rate_deg_s: expected a number, got string \"fast\"".
#pragma once

#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace imunav::sim::detail {

using nlohmann::json;

// Parses a JSON file: syntax errors name the file and the line, a key repeated in one object is an error.
json parse_json_file_strict(const std::string& path);
json parse_json_text_strict(const std::string& text, const std::string& source);

[[noreturn]] void fail(const std::string& source, const std::string& path, const std::string& message);
std::string describe(const json& j);
std::string join_path(const std::string& path, const std::string& key);
std::string index_path(const std::string& path, std::size_t i);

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
  ObjectReader(const json& j, std::string source, std::string path);

  const std::string& source() const { return source_; }
  const std::string& path() const { return path_; }
  std::string key_path(const std::string& key) const { return join_path(path_, key); }
  bool has(const std::string& key) const { return j_.contains(key); }
  const json& object() const { return j_; }
  // The value (and marks the key used); nullptr when absent.
  const json* get(const std::string& key);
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
  const json& j_;
  std::string source_, path_;
  std::set<std::string> used_;
  std::vector<std::string> asked_;  // every key that was asked for (the known keys, for suggestions)
};

double read_number(const json& j, const std::string& source, const std::string& path, const Bounds& b);

}  // namespace imunav::sim::detail
