// The GNSS-aided reference pass (engine internal): one forward pass that records the
// magnetometer instead of fusing it and samples the state, so that the magnetometer judge
// (mag_check.hpp) and the platform detection (platform_check.hpp) see an attitude and a velocity
// that owe nothing to the magnetometer. Run once, before the pass that makes the output, over
// the recording's start up to ten minutes of motion. The detection's track is then taken from
// the smoothed pass over its first five minutes of motion: the forward heading after a start in
// motion or a gap wanders by several of its sigmas, and the mounting estimate takes it whole.
#pragma once

#include <cmath>
#include <vector>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/platform.hpp"
#include "initial_alignment.hpp"
#include "pass.hpp"
#include "setup.hpp"

namespace imunav::engine {

// The pass stops after this much motion (speed above kReferenceMinSpeed_m_s, heading known to
// kReferenceMaxSigmaYaw_rad), or at the end of the recording.
constexpr double kReferenceMoving_s = 600;
constexpr double kReferenceMinSpeed_m_s = 0.5;
constexpr double kReferenceMaxSigmaYaw_rad = 15.0 * M_PI / 180.0;
// The track (the platform detection's) ends after this much of that motion: the pass keeps the
// smoother's checkpoints up to there and smooths its span (smooth_track in reference_pass.cpp;
// the replays cost about one more forward pass over it).
constexpr double kReferenceTrackMoving_s = 300;

struct ReferencePass {
  bool ran = false;  // false: no GNSS or no initial heading (nothing to refer to), or not needed
  std::vector<MagProbe> mag;
  std::vector<TrackSample> track;  // every Pass::kTrackProbeInterval_s, up to kReferenceTrackMoving_s of motion
  bool track_smoothed = false;     // its attitude and velocity are the smoothed pass's
  double t_end = NAN;              // the last IMU epoch the pass reached (before the end: it had seen
                                   // kReferenceMoving_s of motion)
};

// Whether the judge or the detection needs the pass with this configuration.
bool reference_pass_needed(const imunav::Config& config, const Setup& su);

// The pass, if needed and possible (GNSS on, heading known); its counts go nowhere.
ReferencePass run_reference_pass(const imunav::Dataset& data, const imunav::Config& config, const Setup& su,
                                 const FuseSummary& sum, const InitialHeading& heading);

}  // namespace imunav::engine
