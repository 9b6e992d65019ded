// Platform detection on a recording (engine internal): the detectors' inputs (the reference
// pass's track, the still flags and steps of the IMU), the decision (imunav/engine/platform.hpp)
// and the aid it implies switched on in the setup, with the vehicle mounting where it can be
// estimated.
#pragma once

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "reference_pass.hpp"
#include "setup.hpp"

namespace imunav::engine {

// Into sum.platform; configured aids (vehicle.enabled, walking.enabled) stay as they are and
// only take the estimated mounting.
void decide_platform(const imunav::Config& config, Setup& su, FuseSummary& sum, const ReferencePass& ref);

}  // namespace imunav::engine
