// Deterministic random numbers for the simulator: the same seed gives the same stream on every
// platform (std:: distributions are implementation-defined, so we do not use them).
#pragma once

#include <cmath>
#include <cstdint>

namespace auv::sim {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed ^ 0x9E3779B97F4A7C15ull) {}
  // splitmix64
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Box-Muller).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// Seed of one random stream, derived per purpose (1: plant uncertainty, 2: navigation noise)
// and vehicle, so that adding noise does not change the plants. Shared by every runner (the
// in-process SIL and the SIL over CAN must draw identical streams).
inline std::uint64_t sub_seed(std::uint64_t seed, std::uint64_t purpose, std::uint64_t vehicle) {
  Rng r(seed * 1000003ull + purpose * 7919ull + vehicle);
  return r.next();
}

}  // namespace auv::sim
