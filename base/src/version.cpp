#include "imunav/base/version.hpp"

#ifndef IMUNAV_VERSION
#error "IMUNAV_VERSION must be defined by the build (see base/CMakeLists.txt)"
#endif

namespace imunav {

const char* version() noexcept { return IMUNAV_VERSION; }

}  // namespace imunav
