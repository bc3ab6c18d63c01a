// A seeded generator whose streams do not depend on the standard library's distribution
// algorithms, so the same seed gives the same run on every conforming compiler.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace camsonar {

class Rng {
 public:
  // `stream` separates independent parts of the simulation (trajectory, sonar, rendering ...),
  // so that changing how many draws one part makes does not shift the others.
  Rng(uint64_t seed, uint64_t stream) : engine_(Mix(seed * 0x9E3779B97F4A7C15ULL + stream)) {}

  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int Integer(int lo, int hi_inclusive) {
    return lo + static_cast<int>(Uniform() * (hi_inclusive - lo + 1) * (1.0 - 1e-12));
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  double Normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u1 = Uniform();
    while (u1 <= 1e-300) u1 = Uniform();
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    have_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }
  // Waiting time of a Poisson process with `rate` events per second.
  double Exponential(double rate) { return -std::log(1.0 - Uniform()) / rate; }

 private:
  static uint64_t Mix(uint64_t z) {  // splitmix64 finaliser
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::mt19937_64 engine_;
  bool have_spare_ = false;
  double spare_ = 0;
};

}  // namespace camsonar
