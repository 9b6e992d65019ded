// Private: what the .BIN and the logger CSV readers share about one IMUnav record: the block
// index, the value checks that reject a block, and zeroing the fields of absent blocks.
#pragma once

#include <imunav/io/imunav_log.hpp>

#include <cstddef>
#include <string>

namespace imunav::io::detail {

inline std::size_t idx(ImunavBlock b) { return static_cast<std::size_t>(b); }

// Checks the present blocks of `r`; a block with a bad value is removed and reported.
void validate(ImunavRecord& r, const std::string& where, ImunavReport& rep);

// Fields of absent (or rejected) blocks are zero, as in the .BIN.
void clear_absent(ImunavRecord& r);

}  // namespace imunav::io::detail
