// Deterministic, state-free random helpers on std::mt19937_64 (no cached
// values between calls, so the engine's state alone is a full checkpoint).
#ifndef MTQ_CORE_NN_RANDOM_H_
#define MTQ_CORE_NN_RANDOM_H_

#include <cmath>
#include <cstddef>
#include <random>

namespace mtq::nn {

// Uniform in [0, 1) with 24 random bits (exact in float32).
inline float Uniform01(std::mt19937_64& rng) {
  return static_cast<float>(rng() >> 40) * (1.0f / 16777216.0f);
}

// n standard normals by Box-Muller; consumes ceil(n/2) pairs of draws.
inline void FillNormal(std::mt19937_64& rng, float* out, size_t n) {
  constexpr double kTwoPi = 6.283185307179586;
  for (size_t i = 0; i < n; i += 2) {
    const double u1 = 1.0 - static_cast<double>(rng() >> 11) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    out[i] = static_cast<float>(r * std::cos(kTwoPi * u2));
    if (i + 1 < n) out[i + 1] = static_cast<float>(r * std::sin(kTwoPi * u2));
  }
}

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_RANDOM_H_
