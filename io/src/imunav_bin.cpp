// The IMUnav .BIN: 160-byte little-endian records (imunav_log.hpp has the byte offsets), read
// with resynchronisation on the padding word.
#include <imunav/io/imunav_log.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>
#include <imunav/io/large_buffer.hpp>

#include "bytes.hpp"
#include "imunav_records.hpp"

#include <type_traits>

namespace imunav::io {
namespace {

using detail::clear_absent;
using detail::validate;

// Byte ranges of the blocks within a record: [begin, end).
constexpr std::size_t kBlockBegin[kImunavBlocks] = {0, 56, 68, 96, 156};
constexpr std::size_t kBlockEnd[kImunavBlocks] = {56, 68, 96, 156, 160};
constexpr std::size_t kPaddingOffset = 156;

std::string where_bin(const std::string& name, std::size_t record, std::size_t offset) {
  return name + ": record " + std::to_string(record) + " (byte " + std::to_string(offset) + ")";
}

// Decodes one 160-byte record at p.
ImunavRecord decode_record(const unsigned char* p) {
  ImunavRecord r;
  std::size_t off = 0;
  for_each_imunav_field(r, [&](const char*, ImunavBlock, auto& field) {
    using T = std::remove_reference_t<decltype(field)>;
    field = detail::load_le<T>(p + off);
    off += sizeof(T);
  });
  for (std::size_t b = 0; b < kImunavBlocks; ++b) {
    bool any = false;
    for (std::size_t i = kBlockBegin[b]; i < kBlockEnd[b] && !any; ++i) any = p[i] != 0;
    r.present[b] = any;
  }
  return r;
}

bool padding_at(const unsigned char* p, std::size_t size, std::size_t start) {
  return start + kImunavRecordSize <= size && detail::load_le<std::uint32_t>(p + start + kPaddingOffset) == kImunavPadding;
}

// The next record start > from whose padding word is right and whose successor is also framed
// (or which ends the data); size if there is none.
std::size_t resync(const unsigned char* p, std::size_t size, std::size_t from) {
  for (std::size_t s = from + 1; s + kImunavRecordSize <= size; ++s) {
    if (!padding_at(p, size, s)) continue;
    const std::size_t next = s + kImunavRecordSize;
    if (next + kImunavRecordSize > size || padding_at(p, size, next)) return s;
  }
  return size;
}

}  // namespace

ImunavLog parse_imunav_bin(std::string_view bytes, const std::string& name) {
  ImunavLog log;
  log.path = name;
  if (bytes.empty()) throw InputError(name, 0, "", "file is empty (an IMUnav .BIN holds 160-byte records)", FieldKind::none);
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  ImunavReport& rep = log.report;
  reserve_large(log.records, size / kImunavRecordSize);
  std::size_t pos = 0;
  while (pos < size) {
    const std::size_t index = pos / kImunavRecordSize;
    if (pos + kImunavRecordSize > size) {
      rep.truncated_bytes = size - pos;
      rep.add(where_bin(name, index, pos) + ": truncated last record: " + std::to_string(size - pos) + " of " +
              std::to_string(kImunavRecordSize) + " bytes; dropped");
      break;
    }
    if (!padding_at(p, size, pos)) {
      const std::size_t next = resync(p, size, pos);
      ++rep.bad_records;
      rep.garbage_bytes += next - pos;
      rep.add(where_bin(name, index, pos) + ": field 'padding': " +
              "not 0xA5A5A5A5 (the record framing is broken); skipped " + std::to_string(next - pos) +
              " bytes to the next well-framed record" + (next < size ? " at byte " + std::to_string(next) : " (none)"));
      pos = next;
      continue;
    }
    ImunavRecord r = decode_record(p + pos);
    r.source = index;
    validate(r, where_bin(name, index, pos), rep);
    clear_absent(r);
    log.records.push_back(r);
    pos += kImunavRecordSize;
  }
  rep.records = log.records.size();
  return log;
}

ImunavLog read_imunav_bin(const std::string& path) { return parse_imunav_bin(read_file(path), path); }
bool looks_like_imunav_bin(std::string_view head) {
  return head.size() >= kImunavRecordSize &&
         detail::load_le<std::uint32_t>(reinterpret_cast<const unsigned char*>(head.data()) + kPaddingOffset) ==
             kImunavPadding;
}

}  // namespace imunav::io
