// imunav_wmm_convert: converts NOAA's WMM.COF coefficient file to a GeographicLib magnetic
// model (NAME.wmm + NAME.wmm.cof). The shipped earth/data/magnetic/wmm2025.* were made with
//   imunav_wmm_convert earth/data/magnetic/WMM2025.COF earth/data/magnetic wmm2025
// (likewise WMM2020.COF -> wmm2020 and WMM2015v2.COF -> wmm2015: names have at most 8 characters).
#include <exception>
#include <iostream>

#include "imunav/earth/wmm_convert.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: " << argv[0] << " WMM.COF OUT_DIR NAME\n"
              << "writes OUT_DIR/NAME.wmm and OUT_DIR/NAME.wmm.cof\n";
    return 2;
  }
  try {
    imunav::earth::convert_wmm_cof(argv[1], argv[2], argv[3]);
  } catch (const std::exception& e) {
    std::cerr << "imunav_wmm_convert: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
