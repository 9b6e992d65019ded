// A recording through the online engine (online/engine.hpp), as firmware would run it: every
// sample pushed in the order it would arrive, the output read after each IMU sample. The host
// side of the online engine: `imunav online`, the replay stream for the Cortex-M4
// (bench/mcu/run.sh --replay) and the tests comparing it with the batch engine.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/base/trajectory_row.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/scale_factors.hpp"
#include "imunav/online/engine.hpp"
#include "imunav/online/imunav_online.h"

namespace imunav::engine {

struct OnlineRunOptions {
  // false: online::Engine<double>; true: the float engine through the C API, as on the MCU.
  bool single_precision = false;
  // Fixes are pushed this long after their time stamp (receivers deliver a fix late; it is fused
  // at its own time inside the engine's horizon). Must be below the engine's horizon.
  double gnss_arrival_delay_s = 0.1;
  double horizon_s = 0.25;
  // Writes the replay stream (online/replay_stream.h) here; needs single_precision.
  std::string stream_path;
  // The filter with the IMU scale-factor states (fusion::ScaleFactors, 27 error states); not
  // with the replay stream (the C API runs the 22-state layout).
  bool scale_factor_states = false;
  int expect_every = 10;  // an EXPECT record after every k-th IMU push
  // The host's setup first (what `imunav fuse` decides from the whole recording before its
  // forward pass, which firmware cannot know at its start): the GNSS correlation and latency
  // estimates applied to the fixes, the magnetometer judge (off, de-weighted, spans cut out),
  // the platform detection with the vehicle mounting, and the engine started from the
  // alignment's initial state (online::Engine::seed) when the alignment found a heading. Not
  // with the replay stream (the C API starts by itself).
  bool host_setup = false;
  // Rows from the delayed filter at its own time (every measurement up to it applied, as the
  // host's forward pass writes them; the samples left in the horizon at the end drained), not
  // the output predicted to the newest sample (what firmware reads, corrected a horizon later).
  bool filter_rows = false;
};

// With host_setup: what the host's setup decided.
struct OnlineHostSetup {
  bool used = false;
  bool seeded = false;           // the engine started from the host's initial state
  std::string heading_source;    // the host alignment's (mag | course | fixed; empty: none found)
  std::string platform;          // vehicle | walking | none
  Eigen::Vector3d mount_rpy_deg = Eigen::Vector3d::Zero();  // with the vehicle aid
  double time_offset_s = 0, velocity_lag_s = 0;  // applied to the fixes
  double correlation_noise_scale = 1;
  std::string mag;               // the judge's status: used | deweighted | disabled (or off: no magnetometer)
  std::size_t mag_excluded = 0;  // magnetometer samples in the judge's cut-out spans, not pushed
};

// The online engine's notes (online::Note) of one stream, counted as the host pass counts its
// updates (fused, gated, failed, resets, the NIS and likelihood sums of the fused ones), and the
// fused updates' degrees of freedom (mean NIS / mean dof is 1 for a consistent filter).
struct OnlineStreamNotes : StreamCounts {
  std::size_t dof_sum = 0;
};
struct OnlineNoteCounts {
  OnlineStreamNotes gnss_position, gnss_velocity, mag, zupt, zaru, vehicle, steps;
  std::size_t covariance_repairs = 0;
};

struct OnlineRunSummary {
  imunav_online_config config{};           // what the engine ran with
  online::Counts counts;
  std::size_t rows = 0;
  std::size_t gnss_not_pushed = 0;          // disabled, or below gnss.min_fix
  std::size_t gnss_pending = 0, mag_pending = 0;  // still queued when the recording ended
  double first_navigating_t = 0;            // s; NaN when it never navigated
  ScaleFactorEstimate scale_factors;  // with scale_factor_states (scale_factors.hpp)
  OnlineHostSetup host_setup;
  // What the delayed filter did (its observer): every accepted or gated update (innovations.csv),
  // the gated, failed, reset and repair events (events.csv, at most kMaxEvents) and per stream
  // the NIS sums.
  std::vector<io::Innovation> innovations;
  std::vector<io::FuseEvent> events;
  std::size_t events_dropped = 0;
  OnlineNoteCounts notes;
  std::vector<std::string> warnings;
};

// The configuration the online engine gets from an imunav config and a recording: the IMU rate
// (estimated when 0), process noises, sensor axes, lever arm, alignment sigmas, GNSS and
// magnetometer noises, the WMM field at the first fix, the vehicle aid. Throws InputError for
// settings the online engine does not have (init.heading_source "fixed").
imunav_online_config online_config(const imunav::Dataset& data, const imunav::Config& config,
                                   const OnlineRunOptions& opt, OnlineRunSummary& sum);

// Runs the recording; `row` gets one trajectory row per IMU sample once the engine is past its
// leveling (config.output.rate_hz thins them). Library errors throw (InputError, OutputError).
OnlineRunSummary run_online(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                            const std::function<void(const imunav::TrajectoryRow&)>& row);

}  // namespace imunav::engine
