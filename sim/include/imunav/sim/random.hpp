// Reproducible random numbers for the simulators.
//
// std::mt19937_64 is specified bit for bit by the C++ standard, but the distributions
// (std::normal_distribution, std::uniform_real_distribution) are implementation-defined, so
// the same seed could give other numbers with another standard library. Rng therefore draws
// its uniforms from the raw 64-bit words (53 bits -> [0, 1)) and its normals with the
// Marsaglia polar method (only uniforms, log and sqrt). The same seed gives the same
// sequence with the same libm; sqrt is correctly rounded everywhere, log almost always.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

namespace imunav::sim {

// A well-mixed 64-bit seed for the independent stream `stream` of a run seeded with `seed`
// (SplitMix64 of both), so that each sensor has its own sequence: changing one sensor's
// parameters or rate does not change the noise of the others.
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream);

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t bits() { return engine_(); }
  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  bool bernoulli(double p) { return uniform() < p; }
  // Integer uniform in [lo, hi] (inclusive); hi >= lo.
  long uniform_int(long lo, long hi);
  // Standard normal (Marsaglia polar method; the second value of each pair is kept).
  double normal();
  Eigen::Vector3d normal3() {
    const double x = normal(), y = normal(), z = normal();
    return {x, y, z};
  }
  // A direction uniformly distributed on the unit sphere.
  Eigen::Vector3d unit_vector();

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0;
};

}  // namespace imunav::sim
