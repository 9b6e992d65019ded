// The two per-update files of a fuse run: events.csv (what the filter did about a fault) and
// innovations.csv (the normalised innovation of every fused or gated update). The row types are
// plain data; the engine fills them (engine/fuse.hpp names them in its summary).
//
// events.csv:      t,sensor,event,nis
//   t %.6f; nis: the NIS for gated / numerical_failure, the gap in s for imu_gap, the largest
//   |component| / range for saturated, empty otherwise (%.6g).
// innovations.csv: t,sensor,nis,dof,gated
//   t %.6f; nis %.6g; dof an integer; gated 1 / 0.
// The sensor and event names are to_string() of EventStream and EventKind.
#pragma once

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

// Which measurement stream or part of the filter a row is about, and what happened.
enum class EventStream { Imu, Mag, GnssPosition, GnssVelocity, Filter, Zupt, Zaru, Nhc, Step };
enum class EventKind { Gated, Reset, NumericalFailure, CovarianceRepair, ImuGap, Saturated };
const char* to_string(EventStream s);
const char* to_string(EventKind k);
// The stream named `name` (to_string()); false if there is none.
bool stream_from_string(std::string_view name, EventStream& s);
bool kind_from_string(std::string_view name, EventKind& k);

// One thing the filter did about a fault, at time t (a row of events.csv).
struct FuseEvent {
  double t = 0;
  EventStream stream = EventStream::Filter;
  EventKind kind = EventKind::Gated;
  double value = NAN;  // gated / numerical_failure: the NIS; imu_gap: the gap (s); saturated: max |x| / range
};

// The normalised innovation of one update, fused or gated (a row of innovations.csv):
// NIS = r^T S^-1 r, chi-square with `dof` degrees of freedom when consistent.
struct Innovation {
  double t = 0;
  EventStream stream = EventStream::Filter;
  double nis = NAN;
  int dof = 0;
  bool gated = false;
};

// The file texts, and the files written to PATH.tmp and renamed (base/files.hpp).
std::string events_csv_text(const std::vector<FuseEvent>& events);
void write_events_csv(const std::vector<FuseEvent>& events, const std::string& path);
std::string innovations_csv_text(const std::vector<Innovation>& innovations);
void write_innovations_csv(const std::vector<Innovation>& innovations, const std::string& path);

// Reads innovations.csv; blank lines are skipped, an empty nis reads as NaN. InputError for a
// missing header, a malformed row or an unknown sensor name.
std::vector<Innovation> read_innovations_csv(const std::string& path);
// Reads events.csv the same way (InputError also for an unknown event name: a malformed row).
std::vector<FuseEvent> read_events_csv(const std::string& path);

}  // namespace imunav::io
