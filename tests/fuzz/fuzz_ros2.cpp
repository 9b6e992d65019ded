// libFuzzer target: see fuzz_entries.hpp (imunav::fuzz::ros2) and scripts/fuzz.sh.
#include "fuzz_entries.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { return imunav::fuzz::ros2(data, size); }
