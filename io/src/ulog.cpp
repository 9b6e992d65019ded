// PX4 ULog reader (ulog.hpp): header, flag bits, formats with nested types, subscriptions and
// data messages; every problem counted, the first few described with the byte offset.
#include <imunav/io/ulog.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

namespace imunav::io {

std::size_t ulog_basic_size(UlogBasic b) {
  switch (b) {
    case UlogBasic::int8: case UlogBasic::uint8: case UlogBasic::boolean: case UlogBasic::character: return 1;
    case UlogBasic::int16: case UlogBasic::uint16: return 2;
    case UlogBasic::int32: case UlogBasic::uint32: case UlogBasic::float32: return 4;
    case UlogBasic::int64: case UlogBasic::uint64: case UlogBasic::float64: return 8;
    default: return 0;
  }
}

bool looks_like_ulog(std::string_view head) {
  return head.size() >= sizeof kUlogMagic && std::memcmp(head.data(), kUlogMagic, sizeof kUlogMagic) == 0;
}

namespace {

constexpr std::size_t kHeaderSize = 16;
constexpr std::size_t kMessageHeader = 3;
constexpr std::size_t kMaxMessageSize = 65535;
constexpr int kMaxNesting = 32;  // deeper nesting is taken as corruption (and would cost stack)

std::uint64_t le(const std::string& b, std::size_t at, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t k = 0; k < n; ++k) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(b[at + k])) << (8 * k);
  return v;
}

UlogBasic basic_of(const std::string& t) {
  static const std::pair<const char*, UlogBasic> kTypes[] = {
      {"int8_t", UlogBasic::int8},     {"uint8_t", UlogBasic::uint8},   {"int16_t", UlogBasic::int16},
      {"uint16_t", UlogBasic::uint16}, {"int32_t", UlogBasic::int32},   {"uint32_t", UlogBasic::uint32},
      {"int64_t", UlogBasic::int64},   {"uint64_t", UlogBasic::uint64}, {"float", UlogBasic::float32},
      {"double", UlogBasic::float64},  {"bool", UlogBasic::boolean},    {"char", UlogBasic::character}};
  for (const auto& [name, b] : kTypes)
    if (t == name) return b;
  return UlogBasic::nested;
}

std::string type_letter(char t) {
  if (t >= 0x20 && t < 0x7F) return std::string("'") + t + "'";
  char b[8];
  std::snprintf(b, sizeof b, "0x%02X", static_cast<unsigned char>(t));
  return b;
}

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

bool is_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), is_name_char);
}

// "type name" or "type[n] name" -> field (type, array, name); false if malformed.
bool parse_field(const std::string& text, UlogField& f) {
  const std::size_t sp = text.rfind(' ');
  if (sp == std::string::npos) return false;
  std::string type = text.substr(0, sp);
  f.name = text.substr(sp + 1);
  while (!type.empty() && type.back() == ' ') type.pop_back();
  f.array = 0;
  const std::size_t lb = type.find('[');
  if (lb != std::string::npos) {
    if (type.back() != ']' || lb + 2 > type.size() - 1) return false;
    const std::string n = type.substr(lb + 1, type.size() - lb - 2);
    if (n.empty() || n.size() > 5 || !std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return false;
    f.array = static_cast<std::size_t>(std::stoul(n));
    if (f.array == 0 || f.array > kMaxMessageSize) return false;
    type.resize(lb);
  }
  f.type = type;
  f.basic = basic_of(type);
  return is_name(f.name) && is_name(f.type);
}

class Reader {
 public:
  explicit Reader(UlogLog& log) : log_(log), b_(log.bytes) {}

  void run() {
    if (b_.size() < kHeaderSize)
      throw InputError(log_.path, 0, "", "byte 0: " + std::to_string(b_.size()) +
                                             " byte(s), shorter than the 16-byte ULog header", FieldKind::none);
    if (!looks_like_ulog(b_))
      throw InputError(log_.path, 0, "", "byte 0: not a ULog file (the magic bytes 'ULog' 01 12 35 are missing)",
                       FieldKind::none);
    log_.version = static_cast<std::uint8_t>(b_[7]);
    log_.start_us = le(b_, 8, 8);
    std::size_t pos = kHeaderSize;
    if (b_.size() < pos + kMessageHeader) throw InputError(log_.path, 0, "", "byte 16: no message after the header", FieldKind::none);
    if (b_[pos + 2] == 'B') pos = flag_bits(pos);
    // The data runs: the file up to the first appended offset, then from each offset to the next.
    std::vector<std::size_t> ends;
    if (log_.incompat_flags[0] & 1u) {
      for (std::uint64_t off : log_.appended_offsets) {
        if (off == 0) continue;
        if (off <= pos || off > b_.size() || (!ends.empty() && off <= ends.back())) {
          problem(kHeaderSize, "flag bits: appended-data offset " + std::to_string(off) +
                                   " is outside the file or not after the previous one: ignored");
          continue;
        }
        ends.push_back(static_cast<std::size_t>(off));
      }
    }
    ends.push_back(b_.size());
    for (std::size_t r = 0; r < ends.size(); ++r) {
      if (r > 0) ++log_.report.appended_runs;
      pos = read_run(pos, ends[r], r + 1 < ends.size());
      pos = ends[r];
    }
    if (log_.report.messages == 0)
      throw InputError(log_.path, 0, "", "byte 16: no complete message after the header", FieldKind::none);
  }

 private:
  UlogLog& log_;
  const std::string& b_;
  std::map<std::uint16_t, std::size_t> by_id_;  // msg_id -> subscription
  std::vector<int> resolve_state_;              // per format: 0 not yet, 1 in progress, 2 done
  std::vector<std::uint64_t> last_raw_, high_;  // per subscription: timestamp unwrapping
  bool have_data_ = false;
  std::uint64_t last_data_us_ = 0;

  std::string at(std::size_t offset) const { return "byte " + std::to_string(offset); }

  void problem(std::size_t offset, const std::string& what) { log_.report.add(log_.path + ": " + at(offset) + ": " + what); }

  void skipped(std::size_t offset, char type, const std::string& why) {
    ++log_.report.skipped_messages;
    problem(offset, "message " + type_letter(type) + ": " + why + "; skipped");
  }

  std::size_t flag_bits(std::size_t pos) {
    const std::size_t size = static_cast<std::size_t>(le(b_, pos, 2));
    const std::size_t body = pos + kMessageHeader;
    if (body + size > b_.size() || size < 40) {
      // Too short for the flags: treated as absent (no appended data); a cut file is handled below.
      if (body + size > b_.size()) return pos;
      skipped(pos, 'B', "flag bits of " + std::to_string(size) + " bytes, fewer than 40");
      count('B');
      return body + size;
    }
    for (int k = 0; k < 8; ++k) {
      log_.compat_flags[k] = static_cast<std::uint8_t>(b_[body + k]);
      log_.incompat_flags[k] = static_cast<std::uint8_t>(b_[body + 8 + k]);
    }
    for (int k = 0; k < 3; ++k) log_.appended_offsets[k] = le(b_, body + 16 + 8 * k, 8);
    bool unknown = (log_.incompat_flags[0] & ~1u) != 0;
    for (int k = 1; k < 8; ++k) unknown = unknown || log_.incompat_flags[k] != 0;
    if (unknown) {
      char hex[40];
      std::snprintf(hex, sizeof hex, "%02X %02X %02X %02X %02X %02X %02X %02X", log_.incompat_flags[0],
                    log_.incompat_flags[1], log_.incompat_flags[2], log_.incompat_flags[3], log_.incompat_flags[4],
                    log_.incompat_flags[5], log_.incompat_flags[6], log_.incompat_flags[7]);
      throw InputError(log_.path, 0, "", at(pos) + ": flag bits: unknown incompatible flag bits set (" + hex +
                                             "): the log uses a ULog extension this reader does not know, and the "
                                             "specification requires a reader to refuse it",
                       FieldKind::none);
    }
    count('B');
    return body + size;
  }

  void count(char type) {
    ++log_.report.messages;
    ++log_.report.by_type[type];
  }

  static bool known_type(char t) { return std::strchr("BFIMPQADRLCOS", t) != nullptr && t != 0; }

  // Reads messages in [pos, end); `cut` is true when `end` is an appended-data offset.
  std::size_t read_run(std::size_t pos, std::size_t end, bool cut) {
    while (pos < end) {
      if (pos + kMessageHeader > end) return cut_short(pos, end, cut);
      const std::size_t size = static_cast<std::size_t>(le(b_, pos, 2));
      const char type = b_[pos + 2];
      if (!(type >= 'A' && type <= 'Z')) {
        pos = resync(pos, end, "message type " + type_letter(type) + " is not a ULog message type");
        continue;
      }
      const std::size_t body = pos + kMessageHeader;
      if (body + size > end) return cut_short(pos, end, cut);
      count(type);
      if (!known_type(type)) {
        ++log_.report.unknown_types;
        skipped(pos, type, "unknown message type (" + std::to_string(size) + " bytes)");
      } else {
        message(pos, type, body, size);
      }
      pos = body + size;
    }
    return pos;
  }

  std::size_t cut_short(std::size_t pos, std::size_t end, bool cut) {
    log_.report.truncated_bytes += end - pos;
    if (log_.report.truncated_at == 0) log_.report.truncated_at = pos;
    if (cut)
      problem(pos, "the message here runs past byte " + std::to_string(end) +
                       ", where appended data starts: its " + std::to_string(end - pos) + " byte(s) dropped");
    else
      problem(pos, "the last message is cut short by the end of the file (" + std::to_string(end - pos) +
                       " byte(s) of it present): dropped; the complete messages before it are kept");
    return end;
  }

  std::size_t resync(std::size_t pos, std::size_t end, const std::string& why) {
    ++log_.report.resyncs;
    const std::string_view magic(reinterpret_cast<const char*>(kUlogSyncMagic), sizeof kUlogSyncMagic);
    const std::string_view run(b_.data(), end);
    std::size_t s = run.find(magic, pos + 1);
    std::size_t next = end;
    if (s != std::string_view::npos) next = s >= pos + 1 + kMessageHeader ? s - kMessageHeader : s + magic.size();
    log_.report.garbage_bytes += next - pos;
    problem(pos, why + ": framing lost; " +
                     (next < end ? "going on at the next sync message, byte " + std::to_string(next)
                                 : "no sync message follows, the remaining " + std::to_string(end - pos) +
                                       " byte(s) of this run are skipped"));
    return next;
  }

  std::string text(std::size_t at, std::size_t n) const { return b_.substr(at, n); }

  void message(std::size_t pos, char type, std::size_t body, std::size_t size) {
    switch (type) {
      case 'B': skipped(pos, type, "flag bits not right after the header"); break;
      case 'F': format(pos, text(body, size)); break;
      case 'I': case 'P': case 'M': case 'Q': info(pos, type, body, size); break;
      case 'A': add_logged(pos, body, size); break;
      case 'R':
        if (size < 2) return skipped(pos, type, "too short");
        if (auto it = by_id_.find(static_cast<std::uint16_t>(le(b_, body, 2))); it != by_id_.end())
          log_.subscriptions[it->second].removed_at = pos;
        break;
      case 'D': data(pos, body, size); break;
      case 'L': case 'C': {
        const std::size_t head = type == 'L' ? 9 : 11;
        if (size < head) return skipped(pos, type, "too short for a logged string");
        UlogLoggedString s;
        s.level = static_cast<std::uint8_t>(b_[body]);
        s.timestamp_us = le(b_, body + head - 8, 8);
        s.text = text(body + head, size - head);
        log_.logged.push_back(std::move(s));
        break;
      }
      case 'O': {
        if (size < 2) return skipped(pos, type, "too short for a dropout");
        UlogDropout d{have_data_ ? last_data_us_ : 0, static_cast<std::uint16_t>(le(b_, body, 2)), pos};
        log_.dropouts.push_back(d);
        ++log_.report.dropouts;
        log_.report.dropout_ms += d.duration_ms;
        break;
      }
      case 'S':
        if (size < 8 || std::memcmp(b_.data() + body, kUlogSyncMagic, 8) != 0)
          return skipped(pos, type, "sync message without the sync magic");
        ++log_.report.sync_messages;
        break;
      default: break;
    }
  }

  void format(std::size_t pos, const std::string& def) {
    const std::size_t colon = def.find(':');
    UlogFormat f;
    f.name = def.substr(0, colon);
    if (colon == std::string::npos || !is_name(f.name)) return skipped(pos, 'F', "format without a valid 'name:'");
    std::size_t from = colon + 1;
    while (from < def.size()) {
      std::size_t semi = def.find(';', from);
      if (semi == std::string::npos) semi = def.size();
      const std::string one = def.substr(from, semi - from);
      from = semi + 1;
      if (one.empty()) continue;
      UlogField field;
      if (!parse_field(one, field)) return skipped(pos, 'F', "format '" + f.name + "': malformed field '" + one + "'");
      f.fields.push_back(std::move(field));
    }
    if (f.fields.empty()) return skipped(pos, 'F', "format '" + f.name + "' has no fields");
    if (log_.format_index.count(f.name)) return skipped(pos, 'F', "format '" + f.name + "' defined again");
    log_.format_index[f.name] = static_cast<int>(log_.formats.size());
    log_.formats.push_back(std::move(f));
    resolve_state_.push_back(0);
  }

  // Sizes and offsets of a format and its nested types; false if a type is missing or circular.
  bool resolve(int i, std::string& why, int depth = 0) {
    if (resolve_state_[i] == 2) return log_.formats[i].usable;
    if (resolve_state_[i] == 1) {
      why = "circular nesting through '" + log_.formats[i].name + "'";
      return false;
    }
    if (depth > kMaxNesting) {
      why = "format '" + log_.formats[i].name + "' is nested more than " + std::to_string(kMaxNesting) + " deep";
      return false;  // left unresolved: a shallower path to it may still resolve it
    }
    resolve_state_[i] = 1;
    UlogFormat& f = log_.formats[i];
    std::size_t offset = 0;
    bool ok = true;
    for (UlogField& field : f.fields) {
      std::size_t one = ulog_basic_size(field.basic);
      if (field.basic == UlogBasic::nested) {
        const auto it = log_.format_index.find(field.type);
        if (it == log_.format_index.end()) {
          why = "format '" + f.name + "': field '" + field.name + "' has the unknown type '" + field.type + "'";
          ok = false;
          break;
        }
        if (!resolve(it->second, why, depth + 1)) {
          ok = false;
          break;
        }
        field.nested = it->second;
        one = log_.formats[it->second].size;
      }
      field.offset = offset;
      field.size = one * std::max<std::size_t>(1, field.array);
      offset += field.size;
      if (offset > kMaxMessageSize) {
        why = "format '" + f.name + "' is larger than a message can be";
        ok = false;
        break;
      }
    }
    f.size = offset;
    f.trailing_pad = ok && f.fields.back().padding() ? f.fields.back().size : 0;
    f.usable = ok;
    resolve_state_[i] = 2;
    return ok;
  }

  void info(std::size_t pos, char type, std::size_t body, std::size_t size) {
    const std::size_t skip = type == 'M' || type == 'Q' ? 1 : 0;  // is_continued / default_types
    if (size < skip + 1) return skipped(pos, type, "too short");
    const std::size_t key_len = static_cast<unsigned char>(b_[body + skip]);
    if (skip + 1 + key_len > size) return skipped(pos, type, "key longer than the message");
    const std::string key = text(body + skip + 1, key_len);
    const std::size_t value_at = body + skip + 1 + key_len, value_len = size - skip - 1 - key_len;
    UlogField f;
    if (!parse_field(key, f)) return skipped(pos, type, "malformed key '" + key + "'");
    if (type == 'I') {
      log_.info[f.name] = text(value_at, value_len);
    } else if (type == 'P') {
      if (value_len != 4 || (f.basic != UlogBasic::int32 && f.basic != UlogBasic::float32))
        return skipped(pos, type, "parameter '" + f.name + "' is not an int32_t or float of 4 bytes");
      const std::uint32_t raw = static_cast<std::uint32_t>(le(b_, value_at, 4));
      float v;
      std::memcpy(&v, &raw, 4);
      log_.parameters[f.name] = f.basic == UlogBasic::int32 ? static_cast<double>(static_cast<std::int32_t>(raw)) : v;
    }
  }

  void add_logged(std::size_t pos, std::size_t body, std::size_t size) {
    if (size < 4) return skipped(pos, 'A', "too short for a subscription");
    UlogSubscription s;
    s.multi_id = static_cast<std::uint8_t>(b_[body]);
    s.msg_id = static_cast<std::uint16_t>(le(b_, body + 1, 2));
    s.topic = text(body + 3, size - 3);
    const std::string which = "subscription of '" + s.topic + "' (msg_id " + std::to_string(s.msg_id) + ")";
    if (by_id_.count(s.msg_id)) return skipped(pos, 'A', which + ": msg_id already used");
    const auto it = log_.format_index.find(s.topic);
    std::string why;
    if (it == log_.format_index.end()) {
      why = "no format of that name";
    } else if (!resolve(it->second, why)) {
    } else {
      s.timestamp = log_.field(it->second, "timestamp");
      const UlogBasic t = s.timestamp.basic;
      if (s.timestamp.count != 1 || !(t == UlogBasic::uint64 || t == UlogBasic::uint32 || t == UlogBasic::uint16 ||
                                      t == UlogBasic::uint8))
        why = "no scalar unsigned 'timestamp' field";
      else
        s.format = it->second;
    }
    if (s.format < 0) {
      ++log_.report.skipped_messages;
      problem(pos, "message 'A': " + which + ": " + why + "; its data messages are skipped");
    }
    by_id_[s.msg_id] = log_.subscriptions.size();
    log_.subscriptions.push_back(std::move(s));
    last_raw_.push_back(0);
    high_.push_back(0);
  }

  void data(std::size_t pos, std::size_t body, std::size_t size) {
    if (size < 2) return skipped(pos, 'D', "too short for a data message");
    const std::uint16_t id = static_cast<std::uint16_t>(le(b_, body, 2));
    const auto it = by_id_.find(id);
    if (it == by_id_.end()) return skipped(pos, 'D', "msg_id " + std::to_string(id) + " has no subscription");
    UlogSubscription& s = log_.subscriptions[it->second];
    if (s.format < 0) {
      ++log_.report.skipped_messages;  // described once, at the subscription
      return;
    }
    const UlogFormat& f = log_.formats[s.format];
    const std::size_t n = size - 2;
    if (n > f.size || n + f.trailing_pad < f.size)
      return skipped(pos, 'D', "'" + s.topic + "' data of " + std::to_string(n) + " bytes, its format has " +
                                   std::to_string(f.size) + (f.trailing_pad ? " (" + std::to_string(f.size - f.trailing_pad) + " without the trailing padding)" : ""));
    if (s.timestamp.offset + ulog_basic_size(s.timestamp.basic) > n)
      return skipped(pos, 'D', "'" + s.topic + "' data without its timestamp");
    UlogSample x{body + 2, n, 0, pos};
    const std::size_t ts_bytes = ulog_basic_size(s.timestamp.basic);
    const std::uint64_t raw = le(b_, x.offset + s.timestamp.offset, ts_bytes);
    if (ts_bytes == 8) {
      x.timestamp_us = raw;
    } else {  // a short timestamp wraps: unwrapped by the previous one of the same msg_id
      const std::size_t k = it->second;
      const std::uint64_t span = std::uint64_t{1} << (8 * ts_bytes);
      if (!s.samples.empty() && raw < last_raw_[k]) high_[k] += span;
      last_raw_[k] = raw;
      x.timestamp_us = (high_[k] + raw) * (ts_bytes == 1 ? 1000 : 1);
    }
    s.samples.push_back(x);
    ++log_.report.data_messages;
    have_data_ = true;
    last_data_us_ = x.timestamp_us;
  }
};

}  // namespace

std::vector<const UlogSubscription*> UlogLog::topic(const std::string& name) const {
  std::vector<const UlogSubscription*> out;
  for (const UlogSubscription& s : subscriptions)
    if (s.topic == name && s.format >= 0) out.push_back(&s);
  std::stable_sort(out.begin(), out.end(), [](const auto* a, const auto* b) { return a->multi_id < b->multi_id; });
  return out;
}

UlogFieldRef UlogLog::field(int format, const std::string& field_path) const {
  UlogFieldRef r;
  std::size_t base = 0, from = 0;
  while (format >= 0 && format < static_cast<int>(formats.size()) && formats[format].usable) {
    const std::size_t dot = field_path.find('.', from);
    const std::string name = field_path.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    const UlogFormat& f = formats[format];
    const auto it = std::find_if(f.fields.begin(), f.fields.end(), [&](const UlogField& x) { return x.name == name; });
    if (it == f.fields.end()) return r;
    if (dot == std::string::npos) {
      if (it->basic == UlogBasic::nested) return r;
      r.basic = it->basic;
      r.offset = base + it->offset;
      r.count = std::max<std::size_t>(1, it->array);
      return r;
    }
    if (it->basic != UlogBasic::nested || it->array > 0) return r;
    base += it->offset;
    format = it->nested;
    from = dot + 1;
  }
  return r;
}

double UlogLog::value(const UlogSample& s, const UlogFieldRef& f, std::size_t i) const {
  const std::size_t n = ulog_basic_size(f.basic);
  if (!f.found() || i >= f.count || f.offset + (i + 1) * n > s.size) return std::numeric_limits<double>::quiet_NaN();
  const std::uint64_t raw = le(bytes, s.offset + f.offset + i * n, n);
  switch (f.basic) {
    case UlogBasic::int8: return static_cast<std::int8_t>(raw);
    case UlogBasic::int16: return static_cast<std::int16_t>(raw);
    case UlogBasic::int32: return static_cast<std::int32_t>(raw);
    case UlogBasic::int64: return static_cast<double>(static_cast<std::int64_t>(raw));
    case UlogBasic::float32: {
      const std::uint32_t r32 = static_cast<std::uint32_t>(raw);
      float v;
      std::memcpy(&v, &r32, 4);
      return v;
    }
    case UlogBasic::float64: {
      double v;
      std::memcpy(&v, &raw, 8);
      return v;
    }
    default: return static_cast<double>(raw);
  }
}

std::string UlogLog::info_text(const std::string& name) const {
  const auto it = info.find(name);
  return it == info.end() ? std::string() : it->second;
}

UlogLog parse_ulog(std::string bytes, const std::string& name) {
  UlogLog log;
  log.path = name;
  log.bytes = std::move(bytes);
  Reader(log).run();
  return log;
}

UlogLog read_ulog(const std::string& path) { return parse_ulog(read_file(path), path); }

}  // namespace imunav::io
