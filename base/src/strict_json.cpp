#include "imunav/base/strict_json.hpp"

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>

#include <algorithm>
#include <set>
#include <vector>

namespace imunav::strict_json {

using nlohmann::json;

nlohmann::json parse_json_text(const std::string& text, const std::string& source) {
  struct Frame {
    bool object;
    std::string path;
    std::set<std::string> keys;
    std::string last_key;
    std::size_t count = 0;  // elements so far, for arrays
  };
  std::vector<Frame> stack;
  json::parser_callback_t cb = [&](int /*depth*/, json::parse_event_t ev, json& parsed) -> bool {
    switch (ev) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start: {
        std::string p;
        if (!stack.empty()) {
          Frame& f = stack.back();
          p = f.object ? (f.path.empty() ? f.last_key : f.path + "." + f.last_key)
                       : f.path + "[" + std::to_string(f.count++) + "]";
        }
        stack.push_back({ev == json::parse_event_t::object_start, p, {}, {}, 0});
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case json::parse_event_t::key: {
        if (stack.empty()) break;
        Frame& f = stack.back();
        std::string k = parsed.get<std::string>();
        if (!f.keys.insert(k).second) {
          const std::string full = f.path.empty() ? k : f.path + "." + k;
          throw InputError(source, 0, full, "duplicate key '" + full + "'", FieldKind::none);
        }
        f.last_key = std::move(k);
        break;
      }
      case json::parse_event_t::value:
        if (!stack.empty() && !stack.back().object) ++stack.back().count;
        break;
      default:
        break;
    }
    return true;
  };
  try {
    return json::parse(text, cb);
  } catch (const json::parse_error& e) {
    std::size_t line = 1;
    const std::size_t upto = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    line += static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(upto), '\n'));
    std::string msg = e.what();
    const auto pos = msg.find("] ");
    if (msg.rfind("[json.exception", 0) == 0 && pos != std::string::npos) msg = msg.substr(pos + 2);
    throw InputError(source, line, "", "invalid JSON: " + msg, FieldKind::none);
  } catch (const json::out_of_range& e) {  // a number too large for a double (found by fuzz_config)
    std::string msg = e.what();
    const auto pos = msg.find("] ");
    if (pos != std::string::npos) msg = msg.substr(pos + 2);
    throw InputError(source, 0, "", "invalid JSON: " + msg.substr(0, 120), FieldKind::none);
  }
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> d(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t prev = d[0];
    d[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cur = d[j];
      d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
      prev = cur;
    }
  }
  return d[b.size()];
}

std::string closest_key(const std::string& key, const std::vector<std::string>& candidates, std::size_t max_distance) {
  std::string best;
  std::size_t best_d = max_distance + 1;
  for (const std::string& k : candidates) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

nlohmann::json parse_json_file(const std::string& path) { return parse_json_text(read_file(path), path); }

std::string describe(const nlohmann::json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return std::string("boolean ") + (j.get<bool>() ? "true" : "false");
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "number " + j.dump();
    case json::value_t::string: {
      std::string s = j.dump();
      if (s.size() > 60) s = s.substr(0, 57) + "...";
      return "string " + s;
    }
    case json::value_t::array: return "an array of " + std::to_string(j.size());
    case json::value_t::object: return "an object";
    default: return "a value of type " + std::string(j.type_name());
  }
}

}  // namespace imunav::strict_json
