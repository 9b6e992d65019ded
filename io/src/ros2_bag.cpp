// ROS 2 bag reader (ros2_bag.hpp): the .db3 files through libsqlite3, the CDR of the sensor
// messages through a bounds-checked reader; every problem counted, the first few described
// naming the file, the topic and the message index.
#include <imunav/io/ros2_bag.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>

#include <sqlite3.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

namespace imunav::io {

namespace fs = std::filesystem;

RosType ros_type_of(const std::string& type) {
  static const std::pair<const char*, RosType> kTypes[] = {
      {"sensor_msgs/msg/Imu", RosType::imu},
      {"sensor_msgs/msg/MagneticField", RosType::magnetic_field},
      {"sensor_msgs/msg/NavSatFix", RosType::nav_sat_fix},
      {"nav_msgs/msg/Odometry", RosType::odometry},
      {"sensor_msgs/Imu", RosType::imu},
      {"sensor_msgs/MagneticField", RosType::magnetic_field},
      {"sensor_msgs/NavSatFix", RosType::nav_sat_fix},
      {"nav_msgs/Odometry", RosType::odometry}};
  for (const auto& [name, t] : kTypes)
    if (type == name) return t;
  return RosType::other;
}

bool looks_like_sqlite(std::string_view head) {
  return head.size() >= 16 && std::memcmp(head.data(), kSqliteMagic, 16) == 0;  // the NUL included
}

const RosTopic* RosBag::topic(const std::string& name) const {
  for (const RosTopic& t : topics)
    if (t.name == name) return &t;
  return nullptr;
}

namespace {

// Plain CDR (XCDR1): alignment counted from the end of the 4-byte encapsulation header.
class Cdr {
 public:
  explicit Cdr(std::string_view b) : b_(b) {
    if (b.size() < 4)
      throw CdrError("byte 0: " + std::to_string(b.size()) + " byte(s), shorter than the 4-byte CDR encapsulation header");
    const auto u = [&](std::size_t i) { return static_cast<unsigned char>(b[i]); };
    if (u(0) != 0 || u(1) > 1) {
      char e[160];
      std::snprintf(e, sizeof e, "byte 0: encapsulation %02X %02X is not plain CDR (00 00 big-endian, 00 01 little-endian)", u(0), u(1));
      throw CdrError(e);
    }
    little_ = u(1) == 1;
  }

  template <class T>
  T get(const char* field) {
    align(sizeof(T));
    need(sizeof(T), field);
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, b_.data() + pos_, sizeof(T));
    if (!little_) std::reverse(raw, raw + sizeof(T));
    // The bytes are now little-endian; assemble the value independently of the host's order.
    using U = std::conditional_t<sizeof(T) == 1, std::uint8_t,
              std::conditional_t<sizeof(T) == 2, std::uint16_t, std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>>>;
    U v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v = static_cast<U>(v | (static_cast<U>(raw[i]) << (8 * i)));
    T out;
    std::memcpy(&out, &v, sizeof out);
    pos_ += sizeof(T);
    return out;
  }

  std::string str(const char* field) {
    const std::uint32_t n = get<std::uint32_t>(field);
    need(n, field);
    std::string s(b_.substr(pos_, n));
    pos_ += n;
    if (!s.empty() && s.back() == '\0') s.pop_back();  // the length counts the terminating NUL
    return s;
  }

  void vec3(Eigen::Vector3d& v, const char* field) {
    for (int k = 0; k < 3; ++k) v[k] = get<double>(field);
  }
  template <std::size_t N>
  void doubles(std::array<double, N>& a, const char* field) {
    for (double& x : a) x = get<double>(field);
  }

  RosHeader header() {
    RosHeader h;
    h.sec = get<std::int32_t>("header.stamp.sec");
    h.nanosec = get<std::uint32_t>("header.stamp.nanosec");
    h.frame_id = str("header.frame_id");
    return h;
  }

 private:
  std::string_view b_;
  std::size_t pos_ = 4;
  bool little_ = true;

  void align(std::size_t n) {
    const std::size_t rel = pos_ - 4;
    pos_ += (n - rel % n) % n;
  }
  void need(std::size_t n, const char* field) const {
    if (pos_ > b_.size() || b_.size() - pos_ < n)
      throw CdrError("byte " + std::to_string(pos_) + ": field '" + field + "': needs " + std::to_string(n) +
                     " byte(s), the message has " + std::to_string(b_.size()) + " (cut short)");
  }
};

std::string receive_time(std::int64_t ns) {
  char b[48];
  std::snprintf(b, sizeof b, "%lld.%09lld s", static_cast<long long>(ns / 1000000000),
                static_cast<long long>((ns % 1000000000 + 1000000000) % 1000000000));
  return b;
}

}  // namespace

RosImu decode_ros_imu(std::string_view cdr) {
  Cdr c(cdr);
  RosImu m;
  m.header = c.header();
  for (double& x : m.orientation) x = c.get<double>("orientation");
  c.doubles(m.orientation_covariance, "orientation_covariance");
  c.vec3(m.angular_velocity, "angular_velocity");
  c.doubles(m.angular_velocity_covariance, "angular_velocity_covariance");
  c.vec3(m.linear_acceleration, "linear_acceleration");
  c.doubles(m.linear_acceleration_covariance, "linear_acceleration_covariance");
  return m;
}

RosMagneticField decode_ros_magnetic_field(std::string_view cdr) {
  Cdr c(cdr);
  RosMagneticField m;
  m.header = c.header();
  c.vec3(m.magnetic_field, "magnetic_field");
  c.doubles(m.magnetic_field_covariance, "magnetic_field_covariance");
  return m;
}

RosNavSatFix decode_ros_nav_sat_fix(std::string_view cdr) {
  Cdr c(cdr);
  RosNavSatFix m;
  m.header = c.header();
  m.status = c.get<std::int8_t>("status.status");
  m.service = c.get<std::uint16_t>("status.service");
  m.latitude = c.get<double>("latitude");
  m.longitude = c.get<double>("longitude");
  m.altitude = c.get<double>("altitude");
  c.doubles(m.position_covariance, "position_covariance");
  m.position_covariance_type = c.get<std::uint8_t>("position_covariance_type");
  return m;
}

RosOdometry decode_ros_odometry(std::string_view cdr) {
  Cdr c(cdr);
  RosOdometry m;
  m.header = c.header();
  m.child_frame_id = c.str("child_frame_id");
  c.vec3(m.position, "pose.pose.position");
  c.doubles(m.orientation, "pose.pose.orientation");
  std::array<double, 36> covariance;
  c.doubles(covariance, "pose.covariance");
  c.vec3(m.linear, "twist.twist.linear");
  Eigen::Vector3d angular;
  c.vec3(angular, "twist.twist.angular");
  c.doubles(covariance, "twist.covariance");
  return m;
}

void add_ros2_message(RosBag& bag, std::size_t topic, std::int64_t receive_ns, std::string_view data,
                      const std::string& file) {
  RosTopic& t = bag.topics.at(topic);
  const std::size_t index = t.imu.size() + t.mag.size() + t.fix.size() + t.odom.size() + t.bad;
  try {
    const auto stamp = [&](RosStamp& s) {
      s.receive_ns = receive_ns;
      s.index = index;
    };
    switch (t.kind) {
      case RosType::imu: t.imu.push_back(decode_ros_imu(data)); stamp(t.imu.back()); break;
      case RosType::magnetic_field: t.mag.push_back(decode_ros_magnetic_field(data)); stamp(t.mag.back()); break;
      case RosType::nav_sat_fix: t.fix.push_back(decode_ros_nav_sat_fix(data)); stamp(t.fix.back()); break;
      case RosType::odometry: t.odom.push_back(decode_ros_odometry(data)); stamp(t.odom.back()); break;
      default: return;
    }
    ++bag.report.decoded;
  } catch (const CdrError& e) {
    ++t.bad;
    ++bag.report.bad_messages;
    bag.report.add(file + ": topic '" + t.name + "' (" + t.type + ") message " + std::to_string(index) +
                   " (receive time " + receive_time(receive_ns) + "): " + e.what() + "; skipped");
  }
}

namespace {

struct DbClose {
  void operator()(sqlite3* d) const { sqlite3_close(d); }
};
struct StmtClose {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Db = std::unique_ptr<sqlite3, DbClose>;
using Stmt = std::unique_ptr<sqlite3_stmt, StmtClose>;

[[noreturn]] void fail(const std::string& file, const std::string& what) { throw InputError(file, 0, "", what, FieldKind::none); }

Stmt prepare(sqlite3* db, const std::string& file, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(s);
    fail(file, (rc == SQLITE_NOTADB ? std::string("not an SQLite database: ") : std::string("SQLite: ")) +
                   sqlite3_errmsg(db) + " (in: " + sql + ")");
  }
  return Stmt(s);
}

// Steps a statement; false at the end; InputError on an SQLite error (a damaged file).
bool step(sqlite3* db, sqlite3_stmt* s, const std::string& file) {
  const int rc = sqlite3_step(s);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail(file, std::string("SQLite error while reading (a damaged or incomplete .db3?): ") + sqlite3_errmsg(db));
}

std::string text(sqlite3_stmt* s, int col) {
  const unsigned char* p = sqlite3_column_text(s, col);
  return p ? reinterpret_cast<const char*>(p) : "";
}

void read_db3(RosBag& bag, const std::string& file) {
  {
    std::ifstream in(file, std::ios::binary);
    char head[16] = {};
    in.read(head, sizeof head);
    if (!in || !looks_like_sqlite(std::string_view(head, sizeof head)))
      fail(file, "not an SQLite 3 database (the 16 bytes \"SQLite format 3\\0\" are missing at byte 0): not a rosbag2 .db3 file");
  }
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(file.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) fail(file, std::string("cannot open the SQLite database: ") + (raw ? sqlite3_errmsg(raw) : "out of memory"));
  std::set<std::string> tables;
  {
    Stmt s = prepare(db.get(), file, "SELECT name FROM sqlite_master WHERE type='table'");
    while (step(db.get(), s.get(), file)) tables.insert(text(s.get(), 0));
  }
  if (!tables.count("topics") || !tables.count("messages")) {
    std::string list;
    for (const auto& t : tables) list += (list.empty() ? "" : ", ") + t;
    fail(file, "an SQLite database, but not a rosbag2 bag: it has no 'topics' and 'messages' tables (tables: " +
                   (list.empty() ? std::string("none") : list) + ")");
  }
  if (tables.count("schema") && bag.ros_distro.empty()) {
    Stmt s = prepare(db.get(), file, "SELECT ros_distro FROM schema");
    if (step(db.get(), s.get(), file)) bag.ros_distro = text(s.get(), 0);
  }
  ++bag.report.files;
  bag.files.push_back(file);

  // This file's topic ids -> the bag's topics (by name and type).
  std::map<std::int64_t, std::size_t> ids;
  {
    Stmt s = prepare(db.get(), file, "SELECT id, name, type, serialization_format FROM topics ORDER BY id");
    while (step(db.get(), s.get(), file)) {
      RosTopic t;
      t.name = text(s.get(), 1);
      t.type = text(s.get(), 2);
      t.serialization_format = text(s.get(), 3);
      t.kind = ros_type_of(t.type);
      auto it = std::find_if(bag.topics.begin(), bag.topics.end(),
                             [&](const RosTopic& x) { return x.name == t.name && x.type == t.type; });
      if (it == bag.topics.end()) {
        if (t.kind != RosType::other && t.serialization_format != "cdr") {
          ++bag.report.skipped_topics;
          bag.report.add(file + ": topic '" + t.name + "' (" + t.type + "): serialization format '" +
                         t.serialization_format + "', not cdr: its messages are skipped");
        }
        bag.topics.push_back(std::move(t));
        it = bag.topics.end() - 1;
      }
      ids[sqlite3_column_int64(s.get(), 0)] = static_cast<std::size_t>(it - bag.topics.begin());
    }
  }
  std::set<std::int64_t> decode;
  {
    Stmt s = prepare(db.get(), file, "SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id");
    while (step(db.get(), s.get(), file)) {
      const std::int64_t id = sqlite3_column_int64(s.get(), 0);
      const auto n = static_cast<std::size_t>(sqlite3_column_int64(s.get(), 1));
      bag.report.total_messages += n;
      const auto it = ids.find(id);
      if (it == ids.end()) {
        bag.report.add(file + ": " + std::to_string(n) + " message(s) of topic_id " + std::to_string(id) +
                       ", which the topics table does not list: skipped");
        bag.report.other_messages += n;
        continue;
      }
      RosTopic& t = bag.topics[it->second];
      t.messages += n;
      if (t.kind != RosType::other && t.serialization_format == "cdr")
        decode.insert(id);
      else
        bag.report.other_messages += n;
    }
  }
  if (decode.empty()) return;
  std::string in;
  for (std::int64_t id : decode) in += (in.empty() ? "" : ",") + std::to_string(id);
  Stmt s = prepare(db.get(), file, "SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN (" + in +
                                       ") ORDER BY timestamp, id");
  while (step(db.get(), s.get(), file)) {
    const std::int64_t id = sqlite3_column_int64(s.get(), 0);
    const std::int64_t ns = sqlite3_column_int64(s.get(), 1);
    const void* p = sqlite3_column_blob(s.get(), 2);
    const int n = sqlite3_column_bytes(s.get(), 2);
    add_ros2_message(bag, ids.at(id), ns, std::string_view(static_cast<const char*>(p), p ? static_cast<std::size_t>(n) : 0), file);
  }
}

std::string trim(std::string s) {
  const auto sp = [](unsigned char c) { return std::isspace(c) != 0; };
  while (!s.empty() && sp(static_cast<unsigned char>(s.back()))) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && sp(static_cast<unsigned char>(s[i]))) ++i;
  s.erase(0, i);
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) s = s.substr(1, s.size() - 2);
  return s;
}

// The few keys of metadata.yaml the reader needs, read line by line (the file is written by
// rosbag2 in block style): storage_identifier, compression_format, compression_mode and the
// list under relative_file_paths.
struct BagMetadata {
  std::string storage, compression, compression_mode;
  std::vector<std::string> files;
};

BagMetadata read_metadata(const std::string& path) {
  BagMetadata m;
  std::istringstream in(read_file(path));
  bool in_list = false;
  for (std::string line; std::getline(in, line);) {
    const std::string t = trim(line);
    if (in_list && t.size() >= 2 && t[0] == '-' && t[1] == ' ') {
      m.files.push_back(trim(t.substr(2)));
      continue;
    }
    in_list = false;
    const auto value = [&](const char* key) -> std::optional<std::string> {
      const std::size_t n = std::strlen(key);
      if (t.compare(0, n, key) != 0 || t.size() <= n || t[n] != ':') return std::nullopt;
      return trim(t.substr(n + 1));
    };
    if (const auto v = value("storage_identifier")) m.storage = *v;
    else if (const auto c = value("compression_format")) m.compression = *c;
    else if (const auto cm = value("compression_mode")) m.compression_mode = *cm;
    else if (const auto f = value("relative_file_paths")) in_list = f->empty();
  }
  return m;
}

// "bag_10.db3" after "bag_9.db3": by the number after the last '_', then by name.
bool split_order(const fs::path& a, const fs::path& b) {
  const auto num = [](const fs::path& p) {
    const std::string s = p.stem().string();
    const std::size_t u = s.rfind('_');
    if (u == std::string::npos || u + 1 >= s.size()) return -1L;
    long v = 0;
    for (std::size_t i = u + 1; i < s.size(); ++i) {
      if (!std::isdigit(static_cast<unsigned char>(s[i])) || v > 100000000) return -1L;
      v = v * 10 + (s[i] - '0');
    }
    return v;
  };
  const long na = num(a), nb = num(b);
  return na != nb ? na < nb : a < b;
}

std::vector<std::string> bag_files(const std::string& dir) {
  const fs::path d(dir), meta = d / "metadata.yaml";
  std::vector<std::string> out;
  if (fs::is_regular_file(meta)) {
    const BagMetadata m = read_metadata(meta.string());
    if (!m.storage.empty() && m.storage != "sqlite3")
      fail(meta.string(), "storage_identifier '" + m.storage + "': only sqlite3 (.db3) bags are read" +
                              (m.storage == "mcap" ? std::string(" (no MCAP library is packaged in Debian; docs/ros2.md); write a "
                                                                 "sqlite3 copy with 'ros2 bag convert'")
                                                   : std::string()));
    if (!m.compression.empty())
      fail(meta.string(), "compression_format '" + m.compression + "' (mode '" + m.compression_mode +
                              "'): compressed bags are not read; write an uncompressed copy with 'ros2 bag convert'");
    for (const std::string& f : m.files) {
      // Older rosbag2 versions list the paths with the bag's directory name in front.
      fs::path p = d / f;
      if (!fs::is_regular_file(p)) p = d / fs::path(f).filename();
      if (!fs::is_regular_file(p)) fail(meta.string(), "relative_file_paths lists '" + f + "', which is not in " + dir);
      out.push_back(p.string());
    }
    if (!out.empty()) return out;
  }
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(d, ec))
    if (e.is_regular_file() && e.path().extension() == ".db3") found.push_back(e.path());
  std::sort(found.begin(), found.end(), split_order);
  for (const auto& p : found) out.push_back(p.string());
  if (out.empty()) fail(dir, "a bag directory without .db3 files (and no relative_file_paths in metadata.yaml)");
  return out;
}

}  // namespace

bool is_ros2_bag_dir(const std::string& path) {
  std::error_code ec;
  const fs::path d(path);
  if (!fs::is_directory(d, ec)) return false;
  if (fs::is_regular_file(d / "metadata.yaml", ec) &&
      read_file((d / "metadata.yaml").string()).find("rosbag2_bagfile_information") != std::string::npos)
    return true;
  // Without metadata.yaml: rosbag2's own naming of a bag's first file, <directory name>_0.db3
  // (a folder that merely holds .db3 files is not taken as one bag).
  const std::string dir_name = d.lexically_normal().has_filename() ? d.lexically_normal().filename().string()
                                                                   : d.lexically_normal().parent_path().filename().string();
  return !fs::exists(d / "imu.csv", ec) && fs::is_regular_file(d / (dir_name + "_0.db3"), ec);
}

RosBag read_ros2_bag(const std::string& path) {
  RosBag bag;
  bag.path = path;
  if (fs::is_directory(path)) {
    for (const std::string& f : bag_files(path)) read_db3(bag, f);
  } else {
    read_db3(bag, path);
  }
  return bag;
}

}  // namespace imunav::io
