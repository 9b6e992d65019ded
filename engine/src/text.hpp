// Numbers in the engine's warnings and reasons (engine internal): a few significant digits,
// not std::to_string's six decimals ("1 s", "58.5 uT", "2025.5", not "1.000000 s").
#pragma once

#include <cstdio>
#include <string>

namespace imunav::engine {

inline std::string number_text(double v, int significant = 4) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", significant, v);
  return buf;
}

}  // namespace imunav::engine
