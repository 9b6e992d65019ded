// ROS 2 bags (rosbag2, sqlite3 storage), the format only: the .db3 files of a bag read with
// Debian's libsqlite3, and the CDR messages of the sensor types imunav uses decoded. Which topics
// make a dataset is in ros2_dataset.hpp.
//
// Bag: a directory with metadata.yaml (rosbag2_bagfile_information: storage_identifier,
// relative_file_paths, compression_format) and one or more .db3 files read in that order, or a
// single .db3 file. A .db3 is an SQLite 3 database ("SQLite format 3\0" at byte 0) with the tables
//   topics(id, name, type, serialization_format[, offered_qos_profiles[, type_description_hash]])
//   messages(id, topic_id, timestamp, data)   timestamp: receive time, ns since the UNIX epoch
// (schema version 3+ also has schema, metadata and message_definitions tables; not needed here).
// Messages are read ordered by (timestamp, id) within a file, files in the bag's order.
//
// CDR (XCDR1 plain, as ROS 2's rmw layers write it): a 4-byte encapsulation header (0x00 0x01:
// little-endian, 0x00 0x00: big-endian, two option bytes), then the fields, each aligned to its
// own size counted from the end of the header; a string is a uint32 length (with the terminating
// NUL) and the bytes; fixed arrays inline. Decoded here:
//   std_msgs/Header          builtin_interfaces/Time stamp (int32 sec, uint32 nanosec), string frame_id
//   sensor_msgs/msg/Imu      header, orientation (x,y,z,w), orientation_covariance[9],
//                            angular_velocity (x,y,z), _covariance[9], linear_acceleration, _covariance[9]
//   sensor_msgs/msg/MagneticField  header, magnetic_field (x,y,z, tesla), magnetic_field_covariance[9]
//   sensor_msgs/msg/NavSatFix      header, status (int8 status, uint16 service), latitude,
//                            longitude, altitude, position_covariance[9], uint8 position_covariance_type
//   nav_msgs/msg/Odometry    header, string child_frame_id, pose (position x,y,z, orientation
//                            x,y,z,w, covariance[36]), twist (linear, angular, covariance[36])
// Other types are counted, not read (their message data stays in the database).
//
// What the reader does with problems (none is silent: each is counted in RosBagReport, the first
// few described naming the file, the topic and the message's index in the topic):
//   InputError   not an SQLite database, no topics / messages tables, a bag directory without
//                .db3 files or with a storage other than sqlite3 (MCAP) or compressed files or
//                messages, a listed file missing, an SQLite error while reading.
//   skipped      a topic of a known type whose serialization_format is not "cdr"; a message
//                whose CDR is cut short, has an unknown encapsulation or a string running past its end.
#pragma once

#include <imunav/io/decode_report.hpp>

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

// A CDR message that cannot be decoded; what() is "byte N: ..." (N from the start of the message).
class CdrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The message types read (kinds of RosTopic).
enum class RosType { other, imu, magnetic_field, nav_sat_fix, odometry };

// "sensor_msgs/msg/Imu" -> imu, ..., "nav_msgs/msg/Odometry" -> odometry, anything else -> other. The ROS 1 style names without "/msg/" are accepted too.
RosType ros_type_of(const std::string& type);

struct RosHeader {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  std::string frame_id;
  bool zero() const { return sec == 0 && nanosec == 0; }
  double seconds() const { return static_cast<double>(sec) + 1e-9 * nanosec; }
};

// What every decoded message carries besides its fields.
struct RosStamp {
  RosHeader header;
  std::int64_t receive_ns = 0;  // messages.timestamp
  std::size_t index = 0;        // 0-based position of the message in its topic (bag order)
};

struct RosImu : RosStamp {
  std::array<double, 4> orientation{};  // x, y, z, w
  std::array<double, 9> orientation_covariance{};
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s, the message's frame
  std::array<double, 9> angular_velocity_covariance{};
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();  // m/s^2
  std::array<double, 9> linear_acceleration_covariance{};
};

struct RosMagneticField : RosStamp {
  Eigen::Vector3d magnetic_field = Eigen::Vector3d::Zero();  // tesla
  std::array<double, 9> magnetic_field_covariance{};
};

struct RosNavSatFix : RosStamp {
  std::int8_t status = -1;  // -1 no fix, 0 fix, 1 SBAS, 2 GBAS
  std::uint16_t service = 0;
  double latitude = 0, longitude = 0, altitude = 0;  // deg, deg, m above the WGS84 ellipsoid
  std::array<double, 9> position_covariance{};       // ENU, m^2, row-major
  std::uint8_t position_covariance_type = 0;         // 0 unknown, 1 approximated, 2 diagonal known, 3 known
};

// nav_msgs/msg/Odometry: the pose of child_frame_id in header.frame_id (REP-105: a world-fixed
// frame such as odom or map, z up), the twist in child_frame_id.
struct RosOdometry : RosStamp {
  std::string child_frame_id;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, header.frame_id
  std::array<double, 4> orientation{};                 // x, y, z, w: child frame -> header.frame_id
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();    // twist.linear, m/s, child frame
};

// Decoding one message's bytes (the messages.data blob); CdrError on anything out of bounds.
RosImu decode_ros_imu(std::string_view cdr);
RosMagneticField decode_ros_magnetic_field(std::string_view cdr);
RosNavSatFix decode_ros_nav_sat_fix(std::string_view cdr);
RosOdometry decode_ros_odometry(std::string_view cdr);

// One topic of the bag (topics of the same name in several files are one topic).
struct RosTopic {
  std::string name, type, serialization_format;
  RosType kind = RosType::other;
  std::size_t messages = 0;  // in the bag, of any type
  std::size_t bad = 0;       // of a known type, not decodable (skipped)
  std::vector<RosImu> imu;
  std::vector<RosMagneticField> mag;
  std::vector<RosNavSatFix> fix;
  std::vector<RosOdometry> odom;
};

struct RosBagReport : DecodeReport {
  std::size_t files = 0;
  std::size_t total_messages = 0;    // all messages of all topics
  std::size_t decoded = 0;           // messages of the known types decoded
  std::size_t bad_messages = 0;      // of a known type, not decodable: skipped
  std::size_t skipped_topics = 0;    // of a known type with a serialization format other than cdr
  std::size_t other_messages = 0;    // of other types: counted, not read
};

struct RosBag {
  std::string path;                // as given, for messages
  std::vector<std::string> files;  // the .db3 files, in the order read
  std::string ros_distro;          // the schema table's, when there is one
  std::vector<RosTopic> topics;    // in order of first appearance
  RosBagReport report;

  const RosTopic* topic(const std::string& name) const;
};

constexpr char kSqliteMagic[] = "SQLite format 3";  // and a NUL: 16 bytes

// Content sniffing: the 16 bytes at the start of an SQLite 3 database.
bool looks_like_sqlite(std::string_view head);
// A directory holding a bag: metadata.yaml naming rosbag2_bagfile_information, or (its
// metadata.yaml lost) no imu.csv and rosbag2's name for the first file, <directory name>_0.db3.
bool is_ros2_bag_dir(const std::string& path);

// A bag directory or a .db3 file.
RosBag read_ros2_bag(const std::string& path);

// For the reader and tests: decodes `data` as a message of bag.topics[topic] (per its kind) and
// keeps it, or counts and reports it as bad, naming `file`.
void add_ros2_message(RosBag& bag, std::size_t topic, std::int64_t receive_ns, std::string_view data,
                      const std::string& file);

}  // namespace imunav::io
