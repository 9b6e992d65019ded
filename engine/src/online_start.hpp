// The host's setup handed to the online engine (engine internal, online_run.cpp): what
// `imunav fuse` decides from the whole recording before its forward pass, and which firmware
// cannot know when it starts (it has not seen the recording yet): the GNSS correlation and
// latency estimates, the magnetometer judge, the platform detection with the vehicle mounting,
// and the initial state of the alignment (its first pass carried back to the first sample).
// `imunav online --host-setup` runs the online engine from there, so that what differs between
// the two engines' forward runs is the engines themselves, not what they know at the start.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"
#include "imunav/engine/online_run.hpp"
#include "imunav/fusion/filter.hpp"
#include "initial_alignment.hpp"
#include "setup.hpp"

namespace imunav::engine {

// The initial state at the first IMU sample in the layout L, NED about the datum (the start
// position: x's position is 0 there, to the datum's 1e-7 deg rounding, about 1 cm), or relative
// to the start when there is no geodetic reference.
template <class L>
struct OnlineSeed {
  bool valid = false;  // false: the alignment found no heading (the engine aligns by itself)
  bool datum = false;  // false: no geodetic reference (no fix): x's position relative to the start
  std::int32_t lat_1e7 = 0, lon_1e7 = 0;
  double height_m = 0;
  typename fusion::ErrorStateFilter<double, L>::StateVector x;
  typename fusion::ErrorStateFilter<double, L>::Covariance P;
  bool field_known = false;  // x's field is the model's at the site
};

// The host's setup as the online engine reads it: host_start()'s, or fuse()'s own before its
// forward pass (online_pass). data and config are the run's (the latency applied to the fixes).
struct HostSetup {
  const imunav::Dataset& data;
  const imunav::Config& config;
  const FuseSummary& sum;
  const Setup& su;
  const InitialHeading& heading;
};

// Not copyable or movable: su points into data.
struct HostStart {
  HostStart() = default;
  HostStart(const HostStart&) = delete;
  HostStart& operator=(const HostStart&) = delete;

  imunav::Dataset data;    // the recording with the latency (and velocity lag) applied to its fixes
  imunav::Config config;   // the run's: frame NED, the estimates written in, none left to make
  FuseSummary sum;         // what the setup recorded (alignment, platform, mag_judge, estimates, warnings)
  Setup su;
  InitialHeading heading;
  HostSetup view() const { return {data, config, sum, su, heading}; }
};

// Runs the host's setup on `data` with `config` into `out`: the correlation estimate, the latency
// estimate (as fuse() makes them, when asked for and not given), the fixes moved by the latency,
// then start_run(). Library errors throw as fuse() does.
void host_start(const imunav::Dataset& data, const imunav::Config& config, HostStart& out);

// The alignment's initial state (Pass::begin), for the online engine's Engine::seed.
template <class L>
OnlineSeed<L> online_seed(const HostSetup& hs);

// The recording through the online engine once run_online() has checked `opt` (online_run.cpp);
// hs: the host's setup (data and config are then its), or none.
void run_online_checked(const imunav::Dataset& data, const imunav::Config& config, const OnlineRunOptions& opt,
                        const HostSetup* hs, OnlineRunSummary& sum,
                        const std::function<void(const imunav::TrajectoryRow&)>& row, const Progress& progress);

// fuse()'s forward pass through the online engine (online_pass.cpp): from the setup (the seed,
// the platform and mounting, the magnetometer's judgement), the delayed filter's rows at its own
// time to `sink` (output.rate_hz / output.at_times_s as the host pass picks them), and what it
// did into `sum` in the host pass's terms (counts, events, innovations, scale factors). `hs.sum`
// may be `sum`: the setup is read before anything is written.
void online_pass(const HostSetup& hs, FuseSummary& sum, const RowSink& sink, const Progress& progress);

// Whether a magnetometer sample at t lies in a span the judge cut out (Setup::mag_excluded).
bool in_mag_excluded(const Setup& su, double t);

}  // namespace imunav::engine
