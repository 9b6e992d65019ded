#include <imunav/io/run_csv.hpp>

#include <imunav/base/error.hpp>
#include <imunav/base/files.hpp>

#include <charconv>
#include <cstdio>
#include <exception>
#include <sstream>
#include <stdexcept>

namespace imunav::io {

const char* to_string(EventStream s) {
  switch (s) {
    case EventStream::Imu: return "imu";
    case EventStream::Mag: return "mag";
    case EventStream::GnssPosition: return "gnss_position";
    case EventStream::GnssVelocity: return "gnss_velocity";
    case EventStream::Filter: return "filter";
    case EventStream::Zupt: return "zupt";
    case EventStream::Zaru: return "zaru";
    case EventStream::Nhc: return "nhc";
    case EventStream::Step: return "step";
  }
  return "?";
}

const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::Gated: return "gated";
    case EventKind::Reset: return "reset";
    case EventKind::NumericalFailure: return "numerical_failure";
    case EventKind::CovarianceRepair: return "covariance_repair";
    case EventKind::ImuGap: return "imu_gap";
    case EventKind::Saturated: return "saturated";
  }
  return "?";
}

bool stream_from_string(std::string_view name, EventStream& s) {
  for (EventStream c : {EventStream::Imu, EventStream::Mag, EventStream::GnssPosition, EventStream::GnssVelocity,
                        EventStream::Filter, EventStream::Zupt, EventStream::Zaru, EventStream::Nhc, EventStream::Step})
    if (name == to_string(c)) {
      s = c;
      return true;
    }
  return false;
}

bool kind_from_string(std::string_view name, EventKind& k) {
  for (EventKind c : {EventKind::Gated, EventKind::Reset, EventKind::NumericalFailure, EventKind::CovarianceRepair,
                      EventKind::ImuGap, EventKind::Saturated})
    if (name == to_string(c)) {
      k = c;
      return true;
    }
  return false;
}

std::string events_csv_text(const std::vector<FuseEvent>& events) {
  std::string text = "t,sensor,event,nis\n";
  char buf[64];
  for (const FuseEvent& e : events) {
    std::snprintf(buf, sizeof buf, "%.6f", e.t);
    text += buf;
    text += ',';
    text += to_string(e.stream);
    text += ',';
    text += to_string(e.kind);
    text += ',';
    if (std::isfinite(e.value)) {
      std::snprintf(buf, sizeof buf, "%.6g", e.value);
      text += buf;
    }
    text += '\n';
  }
  return text;
}

void write_events_csv(const std::vector<FuseEvent>& events, const std::string& path) {
  write_file_atomic(path, events_csv_text(events));
}

std::string innovations_csv_text(const std::vector<Innovation>& innovations) {
  std::string text = "t,sensor,nis,dof,gated\n";
  text.reserve(text.size() + 40 * innovations.size());
  // std::to_chars with a precision writes exactly what printf's %.6f / %.6g would, and faster
  // (one row per magnetometer update: hours of a 100 Hz magnetometer are many rows).
  char buf[400];
  for (const Innovation& v : innovations) {
    char* p = std::to_chars(buf, buf + sizeof buf, v.t, std::chars_format::fixed, 6).ptr;
    *p++ = ',';
    for (const char* c = to_string(v.stream); *c;) *p++ = *c++;
    *p++ = ',';
    p = std::to_chars(p, buf + sizeof buf, v.nis, std::chars_format::general, 6).ptr;
    *p++ = ',';
    p = std::to_chars(p, buf + sizeof buf, v.dof).ptr;
    *p++ = ',';
    *p++ = v.gated ? '1' : '0';
    *p++ = '\n';
    text.append(buf, p);
  }
  return text;
}

void write_innovations_csv(const std::vector<Innovation>& innovations, const std::string& path) {
  write_file_atomic(path, innovations_csv_text(innovations));
}

namespace {

// The rows of a run file whose second cell is the sensor (text, so not read_csv of csv.hpp): `row`
// gets the cells and fills one value from them, or throws std::exception for a malformed row.
template <std::size_t N, typename T, typename Row>
std::vector<T> read_sensor_rows(const std::string& path, const char* header, Row row) {
  std::vector<T> out;
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  if (line.rfind(header, 0) != 0) throw InputError(path, 1, "", std::string("expected the header ") + header, FieldKind::none);
  for (std::size_t ln = 2; std::getline(in, line); ++ln) {
    if (line.empty()) continue;
    std::string f[N];
    std::istringstream ls(line);
    for (auto& c : f) std::getline(ls, c, ',');
    T v;
    try {
      row(f, v);
    } catch (const std::exception&) {
      throw InputError(path, ln, "", "malformed row '" + line + "'", FieldKind::none);
    }
    if (!stream_from_string(f[1], v.stream))
      throw InputError(path, ln, "sensor", "unknown sensor '" + f[1] + "' in row '" + line + "'", FieldKind::none);
    out.push_back(v);
  }
  return out;
}

double optional_number(const std::string& cell) { return cell.empty() ? NAN : std::stod(cell); }

}  // namespace

std::vector<Innovation> read_innovations_csv(const std::string& path) {
  return read_sensor_rows<5, Innovation>(path, "t,sensor,nis,dof,gated", [](const std::string* f, Innovation& v) {
    v.t = std::stod(f[0]);
    v.nis = optional_number(f[2]);
    v.dof = std::stoi(f[3]);
    v.gated = f[4] == "1";
  });
}

std::vector<FuseEvent> read_events_csv(const std::string& path) {
  return read_sensor_rows<4, FuseEvent>(path, "t,sensor,event,nis", [](const std::string* f, FuseEvent& e) {
    e.t = std::stod(f[0]);
    if (!kind_from_string(f[2], e.kind)) throw std::invalid_argument("unknown event");
    e.value = optional_number(f[3]);
  });
}

}  // namespace imunav::io
