// Writing a contract dataset directory (docs/dataset-format.md): imu.csv, mag.csv, gnss.csv,
// truth.csv and dataset.json, such that read_dataset() gives back exactly the same data.
//
// Numbers are written with the shortest text that reads back as the same double (std::to_chars),
// an empty cell for "no value" (NaN, or fix -1). Optional columns are written when at least one row
// has a value (gnss h_acc, v_acc, s_acc, fix; the groups vn,ve(,vd) and qw,qx,qy,qz as a whole; gnss vd may be
// empty).
// Every file is written to "<file>.tmp" and renamed, so a reader never sees half a file.
#pragma once

#include <imunav/base/files.hpp>
#include <imunav/base/dataset.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace imunav::io {

// Writes `ds` into `dir` (created if needed): imu.csv always, mag.csv / gnss.csv / truth.csv when
// they have samples (a stale one left from an earlier write is removed), dataset.json always
// (name, description, start_utc, time_origin when not empty; sensor_to_body as a matrix;
// gnss_lever_arm_m). Throws std::invalid_argument for data the contract cannot hold (a non-finite
// required value, infinite optional values, gnss vn,ve given only partly or vd without them,
// truth vn,ve,vd or a quaternion given only partly in a row,
// sensor_to_body not a rotation) and OutputError if a file cannot be written.
void write_dataset(const Dataset& ds, const std::string& dir);

// The texts of the single files (header row first, "\n" line ends).
std::string imu_csv_text(const std::vector<ImuSample>& imu);
std::string mag_csv_text(const std::vector<MagSample>& mag);
std::string gnss_csv_text(const std::vector<GnssSample>& gnss);
std::string truth_csv_text(const std::vector<TruthSample>& truth);
std::string dataset_json_text(const DatasetInfo& info);

// gnss.csv alone (e.g. converted from UBX or NMEA), written atomically.
void write_gnss_csv(const std::vector<GnssSample>& gnss, const std::string& path);


}  // namespace imunav::io
