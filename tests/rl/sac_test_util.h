#ifndef MTQ_TESTS_LEARNING_SAC_TEST_UTIL_H_
#define MTQ_TESTS_LEARNING_SAC_TEST_UTIL_H_

#include <random>

#include "core/batch.h"
#include "core/nn/random.h"
#include "idl/config.pb.h"

namespace mtq::test {

inline mtq::config::SacConfig SmallSacConfig(int hidden = 16, int tasks = 3) {
  mtq::config::SacConfig c;
  c.set_hidden(hidden);
  c.set_layers(2);
  c.set_num_tasks(tasks);
  return c;
}

inline mtq::Batch RandomBatch(uint64_t seed, int n, int tasks) {
  std::mt19937_64 rng(seed);
  mtq::Batch b;
  b.Resize(n);
  nn::FillNormal(rng, b.obs.data(), b.obs.size());
  nn::FillNormal(rng, b.next_obs.data(), b.next_obs.size());
  for (float& a : b.action) a = 2.f * nn::Uniform01(rng) - 1.f;
  nn::FillNormal(rng, b.reward.data(), b.reward.size());
  for (int i = 0; i < n; ++i) {
    b.terminal[i] = (rng() % 5) == 0;
    b.task[i] = static_cast<int32_t>(rng() % tasks);
  }
  return b;
}

}  // namespace mtq::test

#endif  // MTQ_TESTS_LEARNING_SAC_TEST_UTIL_H_
