// Private: the truth-free cost of one filter run (tune.hpp): the negative log-likelihood of the
// fused updates' innovations, from the fuse summary.
#pragma once

#include <cstddef>

#include "imunav/engine/fuse.hpp"

namespace imunav::tuning::detail {

// Sum of ln det S + r^T S^-1 r over the GNSS position, GNSS velocity and magnetometer updates of s;
// their number in *updates when given.
double nll_of(const engine::FuseSummary& s, std::size_t* updates);

}  // namespace imunav::tuning::detail
