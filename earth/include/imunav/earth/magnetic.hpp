// The geomagnetic main field from a spherical-harmonic model (the US/UK World Magnetic Model,
// NOAA NCEI / BGS: WMM2015v2, WMM2020 and WMM2025 are shipped, each valid for five years from
// its epoch; wmm_for_date() picks the one of a recording's date), evaluated with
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

// Which shipped World Magnetic Model to use at a date. The newest model whose validity interval
// holds the date is chosen (at 2020.0 WMM2020, not the end of WMM2015v2). The secular variation
// of a model is linear and meant for its five years only, so outside every shipped model the
// nearest model is evaluated at its nearest edge (clamped): the caller must say so.
struct WmmChoice {
  std::string name;          // file name in the data directory: "wmm2015", "wmm2020", "wmm2025"
  std::string title;         // the model's own name: "WMM2015v2", "WMM2020", "WMM2025"
  double decimal_year = 0;   // the date to evaluate the model at (the date itself unless clamped)
  bool clamped = false;      // the date lies outside every shipped model
};
WmmChoice wmm_for_date(double decimal_year);

}  // namespace imunav::earth
