// The geomagnetic main field from a spherical-harmonic model (by default WMM2025, the
// US/UK World Magnetic Model for 2025-2030, NOAA NCEI / BGS), evaluated with
// GeographicLib::MagneticModel (https://geographiclib.sourceforge.io/C++/doc/magnetic.html).
// Only the core field is modelled: no crustal anomalies, no ionospheric or magnetospheric
// (daily, storm) variations.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "imunav/earth/data_dir.hpp"
#include "imunav/earth/earth.hpp"

namespace GeographicLib {
class MagneticModel;
}

namespace imunav::earth {

class MagneticField {
 public:
  // Loads `dir`/`name`.wmm and `dir`/`name`.wmm.cof (see wmm_convert.hpp). Throws
  // std::runtime_error naming the path when a file is missing or cannot be read.
  explicit MagneticField(const std::string& name = "wmm2025",
                         const std::string& dir = default_data_dir() + "/magnetic");
  ~MagneticField();
  MagneticField(MagneticField&&) noexcept;
  MagneticField& operator=(MagneticField&&) noexcept;

  // Field vector in the local NED axes at `at` (north, east, down), microtesla.
  // Throws std::runtime_error when decimal_year is outside [min_year(), max_year()].
  Eigen::Vector3d field_ned_ut(const Geodetic& at, double decimal_year) const;
  // Declination: angle from true north to the horizontal field, positive east (deg).
  double declination_deg(const Geodetic& at, double decimal_year) const;
  // Inclination (dip): angle of the field below the horizontal, positive down (deg).
  double inclination_deg(const Geodetic& at, double decimal_year) const;

  // The model's validity interval, decimal years.
  double min_year() const;
  double max_year() const;

 private:
  std::unique_ptr<GeographicLib::MagneticModel> model_;
};

}  // namespace imunav::earth
