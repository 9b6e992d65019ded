// Correlated GNSS position errors detected from the recording itself (engine internal). Real
// position errors (multipath, atmosphere) are correlated over seconds to tens of seconds; a
// filter that takes ten fixes a second as independent measurements then reports a position
// sigma far below its error. The fixes themselves tell: over a lag tau the change of a fix minus
// the distance the filter's velocity covers is the change of the fix error, whose mean square is
// the sum of the two fixes' variances when the errors are white and 2 s^2 (1 - e^(-tau/T)) when
// they are first-order Gauss-Markov with correlation time T (the variogram). One forward pass
// over the first kCorrelationWindow_s of GNSS records the fixes and the velocity; the ratio
// g(tau) of the mean square change to its white value (from the reported accuracies) is taken at
// one fix interval and at kLongLag. Applied only when both say correlated: g at one interval
// well below 1 (the changes are much smaller than independent errors of the reported size) and
// g rising significantly with the lag (a white receiver with pessimistic accuracies has a flat
// g). Then T = -tau_long / ln(1 - g(tau_long)) and the position noise's 1-sigma is multiplied by
// sqrt((1 + r) / (2 (1 - r))), r = e^(-dt/T) (about sqrt(T / dt)): the fixes of one correlation
// time then carry the information of about one independent fix. The same factor is applied to
// the vertical. Errors white over the fix interval are left as they are (nothing is applied).
#pragma once

#include "imunav/base/config.hpp"
#include "imunav/base/dataset.hpp"
#include "imunav/engine/fuse.hpp"

namespace imunav::engine {

constexpr double kCorrelationWindow_s = 600;  // the pass runs over this long from the first fix
constexpr int kLongLag = 10;                  // the long lag, in fix intervals

// The estimate for `data` fused with `config` (time offset already applied to the stamps);
// status applied, not_applied (with the reason) or no_gnss. Never throws for the data.
GnssCorrelationEstimate estimate_gnss_correlation(const imunav::Dataset& data, const imunav::Config& config);

}  // namespace imunav::engine
