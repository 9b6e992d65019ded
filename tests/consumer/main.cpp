// Uses the installed headers, libraries and data files: one filter step and the WMM field.
#include <cstdio>

#include "imunav/engine/insfilter_marg.hpp"
#include "imunav/earth/magnetic.hpp"

int main() {
  imunav::InsFilterMARG f;
  f.ReferenceLocation = {40.0, -105.0, 1600.0};
  f.predict({0, 0, -9.80}, {0, 0, 0});
  const auto r = f.fusegps({40.0, -105.0, 1600.0}, 1.0);
  const imunav::earth::MagneticField wmm("wmm2025", CONSUMER_DATA_DIR "/magnetic");
  const Eigen::Vector3d m = wmm.field_ned_ut({40.0, -105.0, 1600.0}, 2026.0);
  std::printf("consumer: states %d, gps residuals %d, field %.1f uT\n", static_cast<int>(f.State().size()),
              static_cast<int>(r.res.size()), m.norm());
  std::printf("consumer: ok\n");
  return 0;
}
