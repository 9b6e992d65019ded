// The online engine's configuration from an imunav configuration and a setup (engine internal):
// the C API's struct, what firmware gets (c_config_of), and for a run on the host the engine's
// own in full precision with the keys the C API lacks (refine).
#pragma once

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/online/engine_types.hpp"
#include "setup.hpp"

namespace imunav::engine {

// The C configuration from a setup already made (make_setup, or the host's whole start_run) and
// what it recorded in fs_sum (the reference, the field there).
// seeded: the engine starts from the host's alignment (its heading source is not the engine's).
imunav_online_config c_config_of(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                                 const Setup& su, const FuseSummary& fs_sum, bool seeded = false);

// The engine's configuration from the run's in full precision (the C configuration's fields
// are floats, whose rounding the tuner's finite differences would see), with what the C API
// does not carry: the aids' noises, rates and still thresholds, the step detector, the
// alignment's priors and limits, the magnetometer judge's limits, and with a setup (su) its
// gates, mounting and magnetometer weight. Not for the replay stream: the Cortex-M4 runs what
// the C configuration holds.
template <typename T>
void refine(online::Config<T>& k, const imunav::Dataset& data, const imunav::Config& config, const Setup* su);

}  // namespace imunav::engine
