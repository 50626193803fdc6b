// Deterministic, state-free random helpers on std::mt19937_64 (no cached
// values between calls, so the engine's state alone is a full checkpoint).
#ifndef MTQ_CORE_NN_RANDOM_H_
#define MTQ_CORE_NN_RANDOM_H_

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>

namespace mtq::nn {

// Uniform in [0, 1) with 24 random bits (exact in float32).
inline float Uniform01(std::mt19937_64& rng) {
  return static_cast<float>(rng() >> 40) * (1.0f / 16777216.0f);
}

// n standard normals by Box-Muller (float32); one engine draw per pair.
inline void FillNormal(std::mt19937_64& rng, float* out, size_t n) {
  constexpr float kTwoPi = 6.2831853071795865f;
  for (size_t i = 0; i < n; i += 2) {
    const uint64_t bits = rng();  // two 24-bit uniforms from one draw
    const float u1 = 1.0f - static_cast<float>(bits >> 40) * (1.0f / 16777216.0f);  // (0, 1]
    const float u2 = static_cast<float>((bits >> 16) & 0xFFFFFF) * (1.0f / 16777216.0f);
    const float r = std::sqrt(-2.0f * std::log(u1));
    out[i] = r * std::cos(kTwoPi * u2);
    if (i + 1 < n) out[i + 1] = r * std::sin(kTwoPi * u2);
  }
}

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_RANDOM_H_
