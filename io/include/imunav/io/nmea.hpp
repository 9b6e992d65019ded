// NMEA 0183 text: GGA, RMC, VTG and GNS sentences of any talker (GP, GN, GL, GA, BD, ...), grouped
// into epochs by their UTC time, and converted to contract gnss.csv rows.
//
// Sentence: "$" address "," fields "*" hh, where hh is the XOR of every character between '$' and
// '*' in hex (NMEA 0183 v4.11, "sentence structure"). The fields used (NMEA 0183 sentence
// definitions; 1-based field numbers after the address):
//   GGA  1 UTC hhmmss.ss, 2-3 lat ddmm.mm N/S, 4-5 lon dddmm.mm E/W, 6 quality, 7 satellites,
//        8 HDOP, 9-10 altitude above mean sea level + 'M', 11-12 geoid separation + 'M', 13 age, 14 station
//   GNS  1 UTC, 2-5 lat/lon, 6 mode (one letter per constellation: N A D P R F E M S), 7 satellites,
//        8 HDOP, 9 altitude MSL, 10 geoid separation, 11 age, 12 station[, 13 navigational status]
//   RMC  1 UTC, 2 status A/V, 3-6 lat/lon, 7 speed over ground (knots), 8 course (deg true),
//        9 date ddmmyy, 10-11 magnetic variation[, 12 mode, 13 navigational status]
//   VTG  1-2 course (deg true) 'T', 3-4 course magnetic 'M', 5-6 speed knots 'N', 7-8 speed km/h 'K'[, 9 mode]
// Lines that are not used (other sentence types, proprietary $P... sentences) are counted by type.
// Problems are counted and reported with line number and field, and never stop the parse:
// a bad or missing checksum (missing: rejected unless NmeaOptions::allow_missing_checksum), a
// malformed field (the sentence is dropped), a line that is not a sentence.
#pragma once

#include <imunav/base/dataset.hpp>
#include <imunav/io/decode_report.hpp>

#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

struct NmeaOptions {
  bool allow_missing_checksum = false;  // accept sentences without "*hh" (counted all the same)
  // h_acc = HDOP * uere_m. NMEA carries no accuracy estimate, only the dilution of precision; the
  // user equivalent range error (1-sigma) turns it into a rough horizontal 1-sigma in metres.
  double uere_m = 2.5;
};

// One epoch: the sentences with the same UTC time (a VTG, which has no time, joins the epoch of
// the sentence before it).
struct NmeaEpoch {
  double sod = NAN;                    // UTC seconds of the day
  int year = 0, month = 0, day = 0;    // UTC date from RMC; 0 when no RMC of this epoch had one
  double lat_deg = NAN, lon_deg = NAN; // from GGA, else GNS, else RMC (status A)
  double alt_msl_m = NAN;              // GGA / GNS altitude above mean sea level
  double geoid_sep_m = NAN;            // GGA / GNS geoid separation (ellipsoid = MSL + separation)
  int gga_quality = -1;                // GGA fix quality 0..8, -1 without GGA
  std::string gns_mode;                // GNS mode letters, empty without GNS
  int satellites = -1;
  double hdop = NAN;
  double speed_m_s = NAN;              // speed over ground from RMC / VTG
  double course_deg = NAN;             // course over ground (true) from RMC / VTG
  bool rmc_void = false;               // an RMC said status V (its position was not used)
  std::size_t line = 0;                // line of the epoch's first sentence
  std::string sentences;               // types that contributed, e.g. "RMC,GGA"

  bool has_date() const { return year != 0; }
};

struct NmeaReport : DecodeReport {
  std::size_t lines = 0;              // non-blank lines
  std::size_t sentences = 0;          // GGA/RMC/VTG/GNS sentences used
  std::size_t bad_checksum = 0;
  std::size_t missing_checksum = 0;   // without "*hh" (rejected unless allowed)
  std::size_t malformed = 0;          // sentences dropped for a bad field or too few fields
  std::size_t not_sentences = 0;      // lines that are not "$..." sentences
  std::size_t untimed = 0;            // VTG before any timed sentence, or a GGA/GNS/RMC with an empty time
  std::map<std::string, std::size_t> skipped;  // other sentences by type ("GSV", "TXT", "P" for proprietary)
  std::size_t skipped_total() const;
};

struct NmeaLog {
  std::string path;
  std::vector<NmeaEpoch> epochs;
  NmeaReport report;
};

// Parses NMEA text from memory (`name` is used in messages) or a file. InputError only if the file
// cannot be read or is empty.
NmeaLog parse_nmea(std::string_view text, const std::string& name, const NmeaOptions& options = {});
NmeaLog read_nmea(const std::string& path, const NmeaOptions& options = {});

bool looks_like_nmea(std::string_view head);  // starts with '$' followed by an address

// Contract fix code from a GGA quality: 0 none -> 0, 1 GPS -> 3 (GGA cannot tell 2D from 3D),
// 2 DGPS -> 4, 3 PPS -> 3, 4 RTK fixed -> 6, 5 RTK float -> 5, and 6 dead reckoning, 7 manual,
// 8 simulator -> 0: those positions are not GNSS measurements and must not be fused as such.
int nmea_fix_from_gga_quality(int quality);
// From GNS mode letters (the best one): R -> 6, F -> 5, D -> 4, A or P -> 3, else 0.
int nmea_fix_from_gns_mode(const std::string& mode);

struct NmeaGnss {
  std::vector<GnssSample> rows;
  // t: UNIX time (UTC seconds since 1970-01-01) when an RMC gives the date, else seconds since
  // 00:00 UTC of the first epoch's day (midnight rollovers continue the count). Said in words here.
  std::string time_origin;
  bool unix_time = false;
  std::size_t no_position = 0;     // epochs without lat/lon (no fix): dropped
  std::size_t no_altitude = 0;     // epochs with lat/lon but no GGA/GNS altitude (RMC only): dropped
  std::size_t msl_only = 0;        // rows whose geoid separation was empty: alt = MSL altitude
  std::size_t not_increasing = 0;  // epochs whose time does not increase: dropped
  std::vector<std::string> warnings;  // one sentence per kind of problem above
};

// Rows: t (above), lat, lon, alt = MSL altitude + geoid separation (height above the ellipsoid),
// h_acc = HDOP * uere_m, no v_acc (NMEA has no vertical accuracy), vn,ve from the speed and course
// over ground of RMC / VTG (vd empty: NMEA has no vertical rate; no s_acc), fix from the GGA
// quality (else the GNS mode).
NmeaGnss nmea_to_gnss(const NmeaLog& log, const NmeaOptions& options = {});

}  // namespace imunav::io
