// An IMUnav recording as a contract dataset (imunav_log.hpp: imunav_to_dataset): the ADIS sample
// counter unwrapped into the time axis, IMU / magnetometer / 3D-fix GNSS samples, gaps counted.
#include <imunav/io/imunav_log.hpp>

#include <imunav/base/rpy_and_dates.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace imunav::io {

Eigen::Matrix3d imunav_default_R_body_sensor() {
  Eigen::Matrix3d R;
  R << 0, 1, 0,  //
      1, 0, 0,   //
      0, 0, -1;
  return R;
}

Dataset imunav_to_dataset(const ImunavLog& log, const ImunavOptions& options, ImunavConversion* conv_out) {
  using B = ImunavBlock;
  Dataset ds;
  ImunavConversion c;
  const std::string name = std::filesystem::path(log.path).filename().string();
  ds.dir = log.path;
  ds.info.name = std::filesystem::path(log.path).stem().string();
  ds.info.R_body_sensor = options.R_body_sensor;
  const bool mpu = options.imu == ImunavImu::mpu;
  const ImunavBlock imu_block = mpu ? B::mpu : B::adis;

  bool have_prev = false;
  std::uint32_t prev_cnt = 0;
  std::uint64_t unwrapped = 0;
  for (const ImunavRecord& r : log.records) {
    if (!r.has(B::adis)) {
      ++c.untimed_records;
      continue;
    }
    const std::uint32_t cnt = r.adis_cnt & 0xFFFFu;
    if (!have_prev) {
      unwrapped = cnt;
      have_prev = true;
    } else {
      const std::uint32_t d = (cnt - prev_cnt) & 0xFFFFu;
      if (d == 0) {
        ++c.repeated_counts;
        ds.warnings.push_back(name + ": record " + std::to_string(r.source) + ": adisDataCNT " + std::to_string(cnt) +
                              " repeats the previous record's; record dropped");
        continue;
      }
      if (cnt < prev_cnt) ++c.wraps;
      if (d > 1) {
        ++c.gaps;
        c.missing_samples += d - 1;
        if (d - 1 > c.largest_gap) {
          c.largest_gap = d - 1;
          c.largest_gap_record = r.source;
          c.largest_gap_from = prev_cnt;
          c.largest_gap_to = cnt;
          c.largest_gap_t = static_cast<double>(unwrapped + d) / kImunavCounterRateHz;
        }
      }
      unwrapped += d;
    }
    prev_cnt = cnt;
    const double t = static_cast<double>(unwrapped) / kImunavCounterRateHz;
    if (ds.imu.empty() && ds.mag.empty() && ds.gnss.empty()) c.t_first = t;
    c.t_last = t;

    if (r.has(imu_block)) {
      ImuSample s;
      s.t = t;
      if (mpu) {
        s.f_s = Eigen::Vector3d(r.mpu_accel[0], r.mpu_accel[1], r.mpu_accel[2]);
        s.w_s = Eigen::Vector3d(r.mpu_gyro[0], r.mpu_gyro[1], r.mpu_gyro[2]);
      } else {
        s.f_s = Eigen::Vector3d(r.adis_accel[0], r.adis_accel[1], r.adis_accel[2]);
        s.w_s = Eigen::Vector3d(r.adis_gyro[0], r.adis_gyro[1], r.adis_gyro[2]);
      }
      ds.imu.push_back(s);
    } else {
      ++c.no_imu_block;
    }
    if (r.has(B::mag)) ds.mag.push_back({t, Eigen::Vector3d(r.lsm_mag[0], r.lsm_mag[1], r.lsm_mag[2])});
    if (r.has(B::gnss)) {
      if (r.fix_type != 3 && r.fix_type != 4) {
        ++c.gnss_no_fix;
      } else {
        GnssSample g;
        g.t = t;
        g.lat_deg = r.lat;
        g.lon_deg = r.lon;
        g.alt_m = r.height / 1000.0;
        g.h_acc_m = r.h_acc / 1000.0;
        g.v_acc_m = r.v_acc / 1000.0;
        g.fix = 3;
        ds.gnss.push_back(g);
        if (c.first_fix_utc.empty()) {
          char b[32];
          std::snprintf(b, sizeof b, "%04u-%02u-%02uT%02u:%02u:%02uZ", static_cast<unsigned>(r.year),
                        static_cast<unsigned>(r.month), static_cast<unsigned>(r.day), static_cast<unsigned>(r.hour),
                        static_cast<unsigned>(r.min), static_cast<unsigned>(std::min<std::uint32_t>(r.sec, 59)));
          if (is_iso8601(b)) {
            c.first_fix_utc = b;
            c.first_fix_t = t;
          } else {
            ds.warnings.push_back(name + ": record " + std::to_string(r.source) + ": the first 3D fix has no valid UTC date (" +
                                  b + "); start_utc not set");
          }
        }
      }
    }
  }
  c.imu_samples = ds.imu.size();
  c.mag_samples = ds.mag.size();
  c.gnss_fixes = ds.gnss.size();

  ds.info.start_utc = c.first_fix_utc;
  char b[512];
  std::snprintf(b, sizeof b,
                "ADIS16505 sample counter: t = adisDataCNT / 400 Hz, unwrapped over its 16-bit wrap-around (65535 -> 0) "
                "and continued across missing counts, starting from the first record's counter (t = %.4f s). "
                "A device clock, not UTC.",
                c.t_first);
  ds.info.time_origin = b;
  if (!c.first_fix_utc.empty()) {
    std::snprintf(b, sizeof b, " The first 3D fix (UTC %s) is in the record at t = %.4f s.", c.first_fix_utc.c_str(),
                  c.first_fix_t);
    ds.info.time_origin += b;
  }
  ds.info.description = "IMUnav logger recording " + name + " decoded by imunav decode: IMU = " +
                        (mpu ? "MPU6050" : "ADIS16505-2") +
                        " (400 Hz records), magnetometer = LSM303AGR (uT, uncalibrated), GNSS = u-blox NEO-M8U 3D fixes "
                        "(fixType 3 or 4; fLat/fLon are float32, about 0.4 m resolution; alt = height above the ellipsoid; no velocity: the record has gSpeed and headMot "
                        "but no vertical speed). Sensor axes as recorded; sensor_to_body maps them to FRD.";

  if (c.gaps > 0) {
    std::snprintf(b, sizeof b,
                  "%s: adisDataCNT has %zu gap%s, %llu sample%s missing in total; the largest, %llu missing, before record %zu "
                  "(counter %u -> %u, t = %.4f s). Missing samples are not filled in.",
                  name.c_str(), c.gaps, c.gaps > 1 ? "s" : "", static_cast<unsigned long long>(c.missing_samples),
                  c.missing_samples > 1 ? "s" : "", static_cast<unsigned long long>(c.largest_gap), c.largest_gap_record,
                  c.largest_gap_from, c.largest_gap_to, c.largest_gap_t);
    ds.warnings.push_back(b);
  }
  if (c.untimed_records)
    ds.warnings.push_back(name + ": " + std::to_string(c.untimed_records) +
                          " record(s) without an ADIS block (no counter, so no time): their other blocks were dropped");
  if (c.no_imu_block)
    ds.warnings.push_back(name + ": " + std::to_string(c.no_imu_block) + " record(s) without the " +
                          imunav_block_name(imu_block) + " block: no IMU sample there");
  if (c.gnss_no_fix)
    ds.warnings.push_back(name + ": " + std::to_string(c.gnss_no_fix) +
                          " GNSS block(s) without a 3D fix (fixType not 3 or 4) were not used");
  if (conv_out) *conv_out = c;
  return ds;
}

}  // namespace imunav::io
