// Private: the tunable parameters' table entries and the optimiser's coordinate u of a value
// (tune.hpp: u = ln(value), or value / linear_unit for a parameter that may be zero or negative).
#pragma once

#include <string>

#include "imunav/tuning/tune.hpp"

namespace imunav::tuning::detail {

// The entry of a key of tunable_parameters(); std::invalid_argument if there is none.
const TunableInfo& info(const std::string& key);

double u_of_value(const std::string& key, double v);
double value_of_u(const std::string& key, double u);

}  // namespace imunav::tuning::detail
