#include "imunav/sim/allan_variance.hpp"

#include <cmath>

namespace imunav::sim {

double allan_variance_white(double density, double tau_s) { return density * density / tau_s; }
double allan_variance_random_walk(double k, double tau_s) { return k * k * tau_s / 3.0; }
double allan_variance_gauss_markov(double sigma, double correlation_s, double tau_s) {
  if (!(correlation_s > 0) || sigma == 0) return 0;
  const double u = tau_s / correlation_s;
  // Series for small u (cancellation): 2u - 3 + 4e^-u - e^-2u = (2/3) u^3 - u^4 / 2 + ...
  if (u < 1e-3) return sigma * sigma * (2.0 / 3.0 * u - 0.5 * u * u);
  return sigma * sigma * (2 * u - 3 + 4 * std::exp(-u) - std::exp(-2 * u)) / (u * u);
}
double allan_variance_quantization(double step, double rate_hz, double tau_s) {
  return step * step / (12.0 * rate_hz * tau_s);
}

}  // namespace imunav::sim
