// Private helpers shared by the JSON readers (dataset.json, config files).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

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

}  // namespace imunav::strict_json
