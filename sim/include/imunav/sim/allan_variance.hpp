// The Allan variances of the standard noise terms of inertial sensors (IEEE Std 952-1997,
// Annex C; IEEE Std 1554-2005): what a simulated sensor's Allan deviation must follow.
#pragma once

namespace imunav::sim {

// Allan variances of the noise terms at averaging time tau (s):
//   white noise of density N (units/sqrt(Hz)):          N^2 / tau
//   random walk of the rate, K (units/s/sqrt(Hz)):      K^2 tau / 3
//   first-order Gauss-Markov, stationary sigma, correlation time T, u = tau / T:
//     sigma^2 (2u - 3 + 4 e^-u - e^-2u) / u^2     (peak ADEV 0.6174 sigma at u = 1.89)
//   rounding to a step q, per sample at fs (white, variance q^2/12): q^2 / (12 fs tau)
double allan_variance_white(double density, double tau_s);
double allan_variance_random_walk(double k, double tau_s);
double allan_variance_gauss_markov(double sigma, double correlation_s, double tau_s);
double allan_variance_quantization(double step, double rate_hz, double tau_s);

}  // namespace imunav::sim
