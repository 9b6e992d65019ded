// The strict reader of one JSON object (strict_json.hpp: ObjectReader).
#include "imunav/base/strict_json.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "imunav/base/error.hpp"

namespace imunav::strict_json {

using nlohmann::json;

namespace {

std::string format_bound(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

[[noreturn]] void fail(const std::string& source, const std::string& path, const std::string& message) {
  throw imunav::InputError(source, 0, path, path.empty() ? message : path + ": " + message, imunav::FieldKind::none);
}

std::string join_path(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string index_path(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string Bounds::text() const {
  const double inf = std::numeric_limits<double>::infinity();
  if (lo == -inf && hi == inf) return "";
  if (hi == inf) return std::string(lo_open ? "> " : ">= ") + format_bound(lo);
  if (lo == -inf) return std::string(hi_open ? "< " : "<= ") + format_bound(hi);
  return std::string("in ") + (lo_open ? "(" : "[") + format_bound(lo) + ", " + format_bound(hi) + (hi_open ? ")" : "]");
}

double read_number(const json& j, const std::string& source, const std::string& path, const Bounds& b) {
  if (!j.is_number()) fail(source, path, "expected a number, got " + describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(source, path, "expected a finite number");
  if (!b.contains(v)) fail(source, path, "must be " + b.text() + ", got " + j.dump());
  return v;
}

ObjectReader::ObjectReader(const json& j, std::string source, std::string path)
    : j_(j), source_(std::move(source)), path_(std::move(path)) {
  if (!j_.is_object()) fail(source_, path_, "expected an object, got " + describe(j_));
}

const json* ObjectReader::get(const std::string& key) {
  asked_.push_back(key);
  const auto it = j_.find(key);
  if (it == j_.end()) return nullptr;
  used_.insert(key);
  return &*it;
}

std::optional<double> ObjectReader::opt_number(const std::string& key, const Bounds& b) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  return read_number(*v, source_, key_path(key), b);
}

double ObjectReader::number(const std::string& key, double def, const Bounds& b) {
  return opt_number(key, b).value_or(def);
}

double ObjectReader::required_number(const std::string& key, const Bounds& b) {
  const std::optional<double> v = opt_number(key, b);
  if (!v) fail_key(key, "missing (a number" + (b.text().empty() ? std::string() : " " + b.text()) + " is required)");
  return *v;
}

std::optional<long> ObjectReader::opt_integer(const std::string& key, const Bounds& b) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  const double x = read_number(*v, source_, key_path(key), any());
  if (!v->is_number_integer() && !(v->is_number_float() && x == std::floor(x) && std::abs(x) < 9e15))
    fail_key(key, "expected an integer, got " + describe(*v));
  if (!b.contains(x)) fail_key(key, "must be " + b.text() + ", got " + v->dump());
  return static_cast<long>(x);
}

bool ObjectReader::boolean(const std::string& key, bool def) {
  const json* v = get(key);
  if (!v) return def;
  if (!v->is_boolean()) fail_key(key, "expected a boolean, got " + describe(*v));
  return v->get<bool>();
}

std::optional<std::string> ObjectReader::opt_string(const std::string& key) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_string()) fail_key(key, "expected a string, got " + describe(*v));
  return v->get<std::string>();
}

std::optional<std::string> ObjectReader::opt_text(const std::string& key) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  if (v->is_string()) return v->get<std::string>();
  if (!v->is_array()) fail_key(key, "expected a string or an array of strings, got " + describe(*v));
  std::string out;
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& e = (*v)[i];
    if (!e.is_string()) fail(source_, index_path(key_path(key), i), "expected a string, got " + describe(e));
    if (i) out += "\n";
    out += e.get<std::string>();
  }
  return out;
}

std::optional<Eigen::Vector3d> ObjectReader::opt_axes(const std::string& key, const Bounds& b) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  if (v->is_number()) return Eigen::Vector3d::Constant(read_number(*v, source_, key_path(key), b));
  if (!v->is_array() || v->size() != 3)
    fail_key(key, "expected a number or an array of 3 numbers [x, y, z], got " + describe(*v));
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out[i] = read_number((*v)[static_cast<std::size_t>(i)], source_, index_path(key_path(key), static_cast<std::size_t>(i)), b);
  return out;
}

std::optional<Eigen::Vector3d> ObjectReader::opt_vector3(const std::string& key, const Bounds& b) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_array() || v->size() != 3) fail_key(key, "expected an array of 3 numbers [x, y, z], got " + describe(*v));
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out[i] = read_number((*v)[static_cast<std::size_t>(i)], source_, index_path(key_path(key), static_cast<std::size_t>(i)), b);
  return out;
}

std::optional<Eigen::Matrix3d> ObjectReader::opt_matrix3(const std::string& key) {
  const json* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_array() || v->size() != 3) fail_key(key, "expected a 3x3 matrix [[...], [...], [...]], got " + describe(*v));
  Eigen::Matrix3d m;
  for (std::size_t r = 0; r < 3; ++r) {
    const json& row = (*v)[r];
    const std::string rp = index_path(key_path(key), r);
    if (!row.is_array() || row.size() != 3) fail(source_, rp, "expected a row of 3 numbers, got " + describe(row));
    for (std::size_t c = 0; c < 3; ++c)
      m(static_cast<int>(r), static_cast<int>(c)) = read_number(row[c], source_, index_path(rp, c), any());
  }
  return m;
}

void ObjectReader::known_keys(const std::vector<std::string>& keys) {
  asked_.insert(asked_.end(), keys.begin(), keys.end());
  std::set<std::string> saved = used_;
  for (const std::string& k : keys) used_.insert(k);
  finish();
  used_ = std::move(saved);
}

void ObjectReader::finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (used_.count(it.key())) continue;
    const std::string best = closest_key(it.key(), asked_, std::max<std::size_t>(2, it.key().size() / 4));
    fail(source_, key_path(it.key()), "unknown key" + (best.empty() ? std::string() : " (did you mean '" + best + "'?)"));
  }
}

}  // namespace imunav::strict_json
