// Where imunav finds its shipped data files (geomagnetic models, ...).
#pragma once

#include <string>

namespace imunav::earth {

// The data directory, the first of:
//   1. the environment variable IMUNAV_DATA_DIR when it is set and not empty (not checked);
//   2. the earth/data folder of the source tree this library was built from, if it exists;
//   3. <CMAKE_INSTALL_PREFIX>/share/imunav (the configured install prefix), if it exists;
//   4. <directory of the running executable>/../share/imunav (an install relocated with
//      `cmake --install --prefix`), if it exists;
// otherwise the source-tree path of 2 (so that a missing-file error names it).
std::string default_data_dir();

}  // namespace imunav::earth
