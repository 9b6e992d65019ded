// Conversion of NOAA's World Magnetic Model coefficient file (WMM.COF text format) to the
// magnetic-model format read by GeographicLib::MagneticModel.
#pragma once

#include <string>

namespace imunav::earth {

// Reads the WMM coefficient file `cof_path` (header "epoch model-name MM/DD/YYYY", then
// rows "n m g h g_dot h_dot" of Schmidt semi-normalised Gauss coefficients in nT and nT/yr,
// ended by a row of 9s) and writes `out_dir`/`name`.wmm (text metadata, format WMMF-2) and
// `out_dir`/`name`.wmm.cof (binary coefficients), creating `out_dir` if needed.
// The output depends only on the input, so regenerating reproduces the files byte for byte.
// Throws std::runtime_error naming the file (and line) when the input cannot be read or is
// malformed, or when the outputs cannot be written.
void convert_wmm_cof(const std::string& cof_path, const std::string& out_dir,
                     const std::string& name);

}  // namespace imunav::earth
