// Input of the tuning / calibration commands (imunav tune, calibrate, allan): a dataset directory,
// or an IMUnav .BIN / logger CSV decoded in memory exactly as `imunav fuse FILE` does.
#pragma once

#include <string>

#include "imunav/base/dataset.hpp"

namespace imunav::cli {

// A directory: io::read_dataset(); a regular file: an IMUnav log (decode report on stderr unless
// quiet); anything else is an error naming the path.
imunav::Dataset read_dataset_or_log(const std::string& path, bool quiet);

}  // namespace imunav::cli
