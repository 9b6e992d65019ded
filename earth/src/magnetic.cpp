#include "imunav/earth/magnetic.hpp"

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <GeographicLib/MagneticModel.hpp>
#include <GeographicLib/Math.hpp>

namespace imunav::earth {

MagneticField::MagneticField(const std::string& name, const std::string& dir) {
  const std::filesystem::path meta = std::filesystem::path(dir) / (name + ".wmm");
  const std::filesystem::path coeffs = meta.string() + ".cof";
  for (const auto& p : {meta, coeffs})
    if (!std::filesystem::is_regular_file(p))
      throw std::runtime_error("MagneticField: magnetic model file not found: " + p.string() +
                               " (set IMUNAV_DATA_DIR or pass the model directory)");
  try {
    model_ = std::make_unique<GeographicLib::MagneticModel>(name, dir);
  } catch (const std::exception& e) {
    throw std::runtime_error("MagneticField: cannot load magnetic model " + meta.string() +
                             ": " + e.what());
  }
}

MagneticField::~MagneticField() = default;
MagneticField::MagneticField(MagneticField&&) noexcept = default;
MagneticField& MagneticField::operator=(MagneticField&&) noexcept = default;

Eigen::Vector3d MagneticField::field_ned_ut(const Geodetic& at, double decimal_year) const {
  if (!(decimal_year >= min_year() && decimal_year <= max_year())) {
    std::ostringstream msg;
    msg << std::setprecision(10) << "MagneticField: year " << decimal_year << " is outside the validity of magnetic model "
        << model_->MagneticModelName() << " [" << min_year() << ", " << max_year() << "]";
    throw std::runtime_error(msg.str());
  }
  // GeographicLib returns east, north and up components in nanotesla.
  double east_nT, north_nT, up_nT;
  (*model_)(decimal_year, at.lat_deg, at.lon_deg, at.alt_m, east_nT, north_nT, up_nT);
  return Eigen::Vector3d(north_nT, east_nT, -up_nT) * 1e-3;
}

double MagneticField::declination_deg(const Geodetic& at, double decimal_year) const {
  const Eigen::Vector3d b = field_ned_ut(at, decimal_year);
  return GeographicLib::Math::atan2d(b.y(), b.x());
}

double MagneticField::inclination_deg(const Geodetic& at, double decimal_year) const {
  const Eigen::Vector3d b = field_ned_ut(at, decimal_year);
  return GeographicLib::Math::atan2d(b.z(), std::hypot(b.x(), b.y()));
}

double MagneticField::min_year() const { return model_->MinTime(); }
double MagneticField::max_year() const { return model_->MaxTime(); }

WmmChoice wmm_for_date(double decimal_year) {
  struct Model {
    const char* name;
    const char* title;
    double min_year, max_year;  // as in the model files (a test holds them to each other)
  };
  static constexpr Model kModels[] = {  // oldest first
      {"wmm2015", "WMM2015v2", 2015.0, 2020.0},
      {"wmm2020", "WMM2020", 2020.0, 2025.0},
      {"wmm2025", "WMM2025", 2025.0, 2030.0},
  };
  constexpr std::size_t kCount = sizeof kModels / sizeof kModels[0];
  for (std::size_t i = kCount; i-- > 0;) {
    const Model& m = kModels[i];
    if (decimal_year >= m.min_year && decimal_year <= m.max_year) return {m.name, m.title, decimal_year, false};
  }
  const bool before = !(decimal_year > kModels[0].min_year);  // NaN: the oldest model's start
  const Model& m = before ? kModels[0] : kModels[kCount - 1];
  return {m.name, m.title, before ? m.min_year : m.max_year, true};
}

}  // namespace imunav::earth
