// The start of a run (engine internal, fuse.cpp): the input counts, then the setup and the
// initial alignment that every pass over the recording starts from. fuse() and the latency
// estimation's passes (gnss_latency.hpp) start the same way.
#pragma once

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "initial_alignment.hpp"
#include "setup.hpp"

namespace imunav::engine {

// The input counts and the dataset's own warnings; throws InputError for fewer than two IMU samples.
FuseSummary count_inputs(const imunav::Dataset& data);

// make_setup(), the leveling, the initial heading and position, the alignment, the magnetometer
// judge and the platform detection, recorded in `sum`; `heading` is where the pass starts.
Setup start_run(const imunav::Dataset& data, const imunav::Config& config, FuseSummary& sum, InitialHeading& heading);

// For the estimates made on the start of a recording before it is fused (gnss_latency.hpp,
// gnss_correlation.hpp): whether GNSS is on with a usable fix inside the IMU's time span, and
// the first `window_s` of GNSS from the first usable fix, with the IMU and magnetometer
// `imu_margin_s` beyond it (so that every fix, shifted or not, falls between IMU samples).
bool has_usable_gnss_inside_imu(const imunav::Dataset& data, const imunav::Config& config);
imunav::Dataset gnss_window(const imunav::Dataset& data, const imunav::Config& config, double window_s,
                            double imu_margin_s);

}  // namespace imunav::engine
