// The receiver latency estimated from the recording itself (engine internal): a receiver that
// stamps a fix when it arrives (phones, NMEA over a serial line) stamps it 0.1-0.2 s late, and
// the filter's GNSS innovations then carry the vehicle's acceleration times the latency. The
// error state has no clock state; instead the offset is chosen by maximum likelihood over
// forward passes: each candidate offset shifts the fix stamps (as gnss.time_offset_s does) and
// a forward pass over the first gnss.time_offset_window_s scores its GNSS updates with
// ln det S + NIS (-2 ln of the Gaussian innovation likelihood). Every candidate is scored on the
// same updates (the fixes scored in every pass), a gated one at the gate (its NIS capped there):
// gating would otherwise change the set compared and reward an offset for rejecting fixes.
// The innovations see little of a latency at near constant speed: the filter follows a late but
// consistent track (position and velocity late together). So when the fixes carry velocity, the
// velocity's lag is found first against the IMU alone (gnss_velocity_lag.hpp); if it is
// significant the position offset is searched with the velocity held at that lag and scored on
// the position updates only, which a wrong position offset then shifts along the track.
// The offset is applied only when the gain over offset 0 passes a likelihood-ratio test
// (chi-square, 1 dof, gnss.time_offset_p_value), no more updates are gated than at 0, and it
// lies inside (0, gnss.time_offset_max_s): a receiver never stamps a fix early.
#pragma once

#include <cstddef>
#include <vector>

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"

namespace imunav::engine {

// The receiver's delays applied to its fixes: every stamp moved back by offset_s (the fix is then
// at the time it describes) and, with velocity_lag_s, each velocity replaced by the one describing
// that time, interpolated between the consecutive velocities around stamp + velocity_lag_s. A
// fix with no such pair within 3 fix intervals loses its velocity; returns how many did.
std::size_t apply_gnss_delays(std::vector<imunav::GnssSample>& gnss, double offset_s, double velocity_lag_s);

// The estimate for `data` fused with `config` (gnss.time_offset_s 0, gnss.estimate_time_offset
// true); status applied or not_applied (or no_gnss), with the reason. Never throws for the data:
// a window the estimation cannot run on is not_applied with the error as the reason.
GnssLatencyEstimate estimate_gnss_latency(const imunav::Dataset& data, const imunav::Config& config);

}  // namespace imunav::engine
