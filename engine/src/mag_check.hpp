// The magnetometer judge on a recording (engine internal): the samples it needs (the GNSS-aided
// reference pass without the magnetometer for the attitude, the accelerometer for the down
// direction where there is none) and its decision applied to the setup.
#pragma once

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "initial_alignment.hpp"
#include "reference_pass.hpp"
#include "setup.hpp"

namespace imunav::engine {

// Judges the magnetometer (imunav/engine/mag_judge.hpp) into sum.mag_judge, with a warning when
// it is de-weighted or disabled, and sets su.mag_fuse, su.mag_noise_scale and the bias prior.
void judge_mag(const imunav::Dataset& data, const imunav::Config& config, Setup& su, FuseSummary& sum,
               const InitialHeading& heading, const ReferencePass& ref);

}  // namespace imunav::engine
