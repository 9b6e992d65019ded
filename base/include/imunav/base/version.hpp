// The version of imunav (the CMake project version), for --version, summary.json and Python.
#pragma once

namespace imunav {

const char* version() noexcept;

}  // namespace imunav
