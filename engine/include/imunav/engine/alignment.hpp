// In-motion heading alignment from GNSS velocity: the online engine's fit
// (online/include/imunav/online/yaw_alignment.hpp), in double for the host passes.
#pragma once

#include "imunav/online/yaw_alignment.hpp"

namespace imunav::engine {

using YawFromVelocityIncrements = online::YawFromVelocityIncrements<double>;

}  // namespace imunav::engine
