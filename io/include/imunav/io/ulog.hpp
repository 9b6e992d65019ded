// PX4 ULog files (.ulg), the format only: the messages of the published ULog specification
// ("ULog File Format", PX4 developer guide) read into formats, subscriptions and data messages.
// Which topics make a dataset is in ulog_dataset.hpp.
//
// File: a 16-byte header (magic "ULog" 01 12 35, version byte, uint64 start timestamp in us), then
// messages, each a 3-byte header (uint16 msg_size without the header, uint8 msg_type) and its body,
// all little-endian. Definitions section: 'B' flag bits (first message: compat / incompat flags,
// three appended-data offsets), 'F' formats ("name:type field;type[n] field;..."; a type is a basic
// C type or another format, nested), 'I' info, 'M' multi-info, 'P' parameters, 'Q' default
// parameters. Data section (from the first 'A' or 'L'): 'A' add-logged (multi_id, msg_id, topic),
// 'D' data (msg_id, the topic's fields packed; a trailing _padding field is not logged), 'R' remove,
// 'L' / 'C' logged strings, 'O' dropout (ms lost), 'S' sync (8 magic bytes), and 'I' / 'M' / 'P'.
//
// What the reader does with problems (none is silent: each is counted in UlogReport, the first
// few described with the byte offset of the message):
//   InputError   not a ULog (magic), a header cut short, unknown incompat flag bits (the
//                specification requires a reader to refuse those), no message at all.
//   skipped      an unknown message type (the specification says ignore), a message too short
//                for its type, a format that does not parse or whose nested types are missing or
//                circular (its topics are skipped), 'A' for an unknown format or a reused msg_id,
//                'D' for an unknown msg_id or of the wrong size.
//   resync       a message header that cannot be one (type byte not a letter, size 0 for a type
//                that has a body): the reader searches for the next sync message and goes on
//                there; the bytes in between are counted.
//   truncated    a last message cut short: the complete messages before it are kept, the cut
//                one is dropped, and its byte offset reported.
//   appended     appended data (incompat flag bit 0): each offset starts a further data run; the
//                run before it stops there (it may end inside a message, which is dropped).
#pragma once

#include <imunav/io/decode_report.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

// The basic ULog types; `nested` is a field whose type is another format.
enum class UlogBasic { int8, uint8, int16, uint16, int32, uint32, int64, uint64, float32, float64, boolean, character, nested };

struct UlogField {
  std::string type;      // as written: "float", "uint64_t", "sensor_mag" (nested)
  std::string name;      // "gyro_rad", "_padding0"
  UlogBasic basic = UlogBasic::nested;
  std::size_t array = 0;   // 0: a scalar; n: type[n]
  std::size_t offset = 0;  // bytes from the start of the message data
  std::size_t size = 0;    // bytes of the whole field (all elements)
  int nested = -1;         // index into UlogLog::formats of a nested type
  bool padding() const { return name.compare(0, 8, "_padding") == 0; }
};

struct UlogFormat {
  std::string name;
  std::vector<UlogField> fields;
  std::size_t size = 0;          // bytes of the packed fields, a trailing padding field included
  std::size_t trailing_pad = 0;  // bytes of a trailing _padding field (not logged in 'D' messages)
  bool usable = false;           // parsed, every nested type resolved, no circular nesting
};

// A field found by path ("gyro_rad", "esc.0.rpm" style paths use '.' between nested names).
struct UlogFieldRef {
  UlogBasic basic = UlogBasic::nested;
  std::size_t offset = 0;  // from the start of the message data
  std::size_t count = 0;   // elements (1 for a scalar)
  bool found() const { return basic != UlogBasic::nested; }
};

// One data message: where its data is in UlogLog::bytes and its timestamp field, in us
// (uint32 / uint16 timestamps unwrapped; uint8 ones are ms and scaled).
struct UlogSample {
  std::size_t offset = 0;  // of the data (after msg_id) in bytes
  std::size_t size = 0;    // bytes logged (may lack a trailing padding field)
  std::uint64_t timestamp_us = 0;
  std::size_t message_offset = 0;  // of the message header in the file
};

// One 'A' subscription and its data messages in file order.
struct UlogSubscription {
  std::uint16_t msg_id = 0;
  std::uint8_t multi_id = 0;
  std::string topic;
  int format = -1;             // index into UlogLog::formats
  UlogFieldRef timestamp;      // the 'timestamp' field
  std::vector<UlogSample> samples;
  std::size_t removed_at = 0;  // file offset of its 'R' message, 0 if never removed
};

struct UlogLoggedString {
  std::uint8_t level = 0;  // '0' (emergency) .. '7' (debug), as in the Linux kernel
  std::uint64_t timestamp_us = 0;
  std::string text;
};

struct UlogDropout {
  std::uint64_t after_us = 0;  // timestamp of the last data message before it (0 if none)
  std::uint16_t duration_ms = 0;
  std::size_t offset = 0;
};

struct UlogReport : DecodeReport {
  std::size_t messages = 0;          // complete messages read (all types)
  std::map<char, std::size_t> by_type;  // complete messages by msg_type
  std::size_t data_messages = 0;     // 'D' kept
  std::size_t skipped_messages = 0;  // messages read but not used (see the header comment)
  std::size_t unknown_types = 0;     // of those: unknown msg_type
  std::size_t resyncs = 0;           // times the framing was lost and searched for
  std::size_t garbage_bytes = 0;     // bytes skipped while searching
  std::size_t truncated_bytes = 0;   // bytes of the last, incomplete message (or of a run cut by an appended offset)
  std::size_t truncated_at = 0;      // file offset of that message; 0 if none
  std::size_t dropouts = 0;
  std::uint64_t dropout_ms = 0;      // total duration of the dropouts
  std::size_t appended_runs = 0;     // appended-data offsets followed
  std::size_t sync_messages = 0;
};

struct UlogLog {
  std::string path;   // as given, for messages
  std::string bytes;  // the whole file (samples point into it)
  std::uint8_t version = 0;
  std::uint64_t start_us = 0;  // header timestamp
  std::uint8_t compat_flags[8] = {};
  std::uint8_t incompat_flags[8] = {};
  std::uint64_t appended_offsets[3] = {};
  std::vector<UlogFormat> formats;
  std::map<std::string, int> format_index;  // name -> index into formats
  std::vector<UlogSubscription> subscriptions;
  std::map<std::string, std::string> info;    // 'I': key name -> raw value bytes
  std::map<std::string, double> parameters;   // 'P' (the last value) and, when absent, 'Q'
  std::vector<UlogLoggedString> logged;       // 'L' and 'C'
  std::vector<UlogDropout> dropouts;
  UlogReport report;

  // The subscriptions of a topic, by multi_id order.
  std::vector<const UlogSubscription*> topic(const std::string& name) const;
  // A field of a format by name or dotted path into nested types; not found() if absent.
  UlogFieldRef field(int format, const std::string& field_path) const;
  // Element `i` of a field of a sample, as double; NaN if the field is absent or beyond what
  // the message logged.
  double value(const UlogSample& s, const UlogFieldRef& f, std::size_t i = 0) const;
  // An 'I' info value of a char[] key as text, "" if absent.
  std::string info_text(const std::string& name) const;
};

constexpr char kUlogMagic[] = {'U', 'L', 'o', 'g', 0x01, 0x12, 0x35};
constexpr unsigned char kUlogSyncMagic[8] = {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};

// From memory (`name` is used in messages) or from a file.
UlogLog parse_ulog(std::string bytes, const std::string& name);
UlogLog read_ulog(const std::string& path);

// Content sniffing: the 7 magic bytes.
bool looks_like_ulog(std::string_view head);

// Size in bytes of a basic type, 0 for nested.
std::size_t ulog_basic_size(UlogBasic b);

}  // namespace imunav::io
