// Batches drawn by random index from a dataset of normal observations,
// rewards and uniform actions in memory (no env, no replay service): the
// learning core's benches' input, as the PyTorch yardstick's.
#ifndef MTQ_BENCH_SYNTHETIC_BATCHES_H_
#define MTQ_BENCH_SYNTHETIC_BATCHES_H_

#include <cstring>
#include <random>
#include <vector>

#include "core/batch.h"
#include "core/nn/random.h"

namespace mtq::bench {

class SyntheticBatches {
 public:
  SyntheticBatches(int rows, int tasks, uint64_t seed)
      : rows_(rows),
        tasks_(tasks),
        rng_(seed),
        s_(static_cast<size_t>(rows) * kObsDim),
        s2_(s_.size()),
        a_(static_cast<size_t>(rows) * kActDim),
        r_(rows) {
    nn::FillNormal(rng_, s_.data(), s_.size());
    nn::FillNormal(rng_, s2_.data(), s2_.size());
    nn::FillNormal(rng_, r_.data(), r_.size());
    for (float& a : a_) a = 2.f * nn::Uniform01(rng_) - 1.f;
  }

  // The next batch of `size` rows (b resized to it).
  void Next(int size, Batch* b) {
    if (static_cast<int>(b->reward.size()) != size) b->Resize(size);
    for (int i = 0; i < size; ++i) {
      const size_t j = rng_() % rows_;
      std::memcpy(&b->obs[i * kObsDim], &s_[j * kObsDim], sizeof(float) * kObsDim);
      std::memcpy(&b->next_obs[i * kObsDim], &s2_[j * kObsDim], sizeof(float) * kObsDim);
      std::memcpy(&b->action[i * kActDim], &a_[j * kActDim], sizeof(float) * kActDim);
      b->reward[i] = r_[j];
      b->terminal[i] = 0;
      b->task[i] = static_cast<int32_t>(j % tasks_);
    }
  }

 private:
  size_t rows_;
  int tasks_;
  std::mt19937_64 rng_;
  std::vector<float> s_, s2_, a_, r_;
};

}  // namespace mtq::bench

#endif  // MTQ_BENCH_SYNTHETIC_BATCHES_H_
