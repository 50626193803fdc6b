// In-process, seeded MT-SAC learning test: a 2-D point must reach a goal that
// depends on the task (the goal is not in the observation, so the task
// embedding carries it). Near-optimal = return close to the oracle's.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "core/nn/random.h"
#include "rl/sac.h"

namespace mtq::rl {
namespace {

using mtq::config::SacConfig;

constexpr int kHorizon = 20;
constexpr float kSpeed = 0.15f;
const float kGoal[2][2] = {{0.5f, 0.5f}, {-0.5f, -0.4f}};

struct PointEnv {
  float p[2];
  int task = 0;
  int t = 0;
  void Reset(std::mt19937_64& rng, int k) {
    task = k;
    t = 0;
    p[0] = 2.f * nn::Uniform01(rng) - 1.f;
    p[1] = 2.f * nn::Uniform01(rng) - 1.f;
  }
  void Obs(float* o) const {
    std::fill(o, o + kObsDim, 0.f);
    o[0] = p[0];
    o[1] = p[1];
  }
  float Step(const float* a) {
    for (int j = 0; j < 2; ++j) {
      p[j] = std::clamp(p[j] + kSpeed * std::clamp(a[j], -1.f, 1.f), -1.2f, 1.2f);
    }
    ++t;
    return -std::hypot(p[0] - kGoal[task][0], p[1] - kGoal[task][1]);
  }
  bool done() const { return t >= kHorizon; }  // time limit: not a terminal state
};

template <typename ActFn>
double MeanReturn(ActFn act, uint64_t seed, int episodes) {
  std::mt19937_64 rng(seed);
  double total = 0;
  PointEnv env;
  float obs[kObsDim];
  for (int e = 0; e < episodes; ++e) {
    env.Reset(rng, e % 2);
    while (!env.done()) {
      env.Obs(obs);
      std::array<float, 4> a = act(obs, env.task);
      total += env.Step(a.data());
    }
  }
  return total / episodes;
}

TEST(SacLearning, PointReachesTaskGoalNearOptimally) {
  SacConfig cfg;
  cfg.set_hidden(64);
  cfg.set_layers(2);
  cfg.set_num_tasks(2);
  cfg.set_gamma(0.9f);
  cfg.set_actor_lr(1e-3f);
  cfg.set_critic_lr(1e-3f);
  cfg.set_alpha_lr(1e-3f);
  cfg.set_init_alpha(0.1f);
  cfg.set_embedding(SacConfig::ONE_HOT);
  MtSac sac(cfg, 42);
  std::mt19937_64 rng(1);

  // replay
  std::vector<float> obs, act, rew, nobs;
  std::vector<int32_t> task;
  std::vector<uint8_t> term;
  PointEnv env;
  float o[kObsDim], o2[kObsDim];
  int episode = 0;
  env.Reset(rng, 0);
  const int kSteps = 5000, kRandom = 500, kBatch = 64;
  Batch b;
  b.Resize(kBatch);
  Policy current;
  for (int step = 0; step < kSteps; ++step) {
    env.Obs(o);
    std::array<float, 4> a;
    if (step < kRandom) {
      for (float& v : a) v = 2.f * nn::Uniform01(rng) - 1.f;
    } else {
      // weights "broadcast" to the acting policy every 50 steps
      if (step % 50 == 0 || step == kRandom) current = Policy::FromParams(sac.ExportPolicy());
      a = current.Act(o, env.task, false, rng);
    }
    const float r = env.Step(a.data());
    env.Obs(o2);
    obs.insert(obs.end(), o, o + kObsDim);
    act.insert(act.end(), a.begin(), a.end());
    rew.push_back(r);
    nobs.insert(nobs.end(), o2, o2 + kObsDim);
    task.push_back(env.task);
    term.push_back(0);
    if (env.done()) env.Reset(rng, ++episode % 2);
    if (step >= kRandom) {
      const size_t n = rew.size();
      for (int i = 0; i < kBatch; ++i) {
        const size_t j = rng() % n;
        std::copy_n(&obs[j * kObsDim], kObsDim, &b.obs[i * kObsDim]);
        std::copy_n(&nobs[j * kObsDim], kObsDim, &b.next_obs[i * kObsDim]);
        std::copy_n(&act[j * kActDim], kActDim, &b.action[i * kActDim]);
        b.reward[i] = rew[j];
        b.task[i] = task[j];
        b.terminal[i] = term[j];
      }
      sac.Update(b);
    }
  }
  Policy pol = Policy::FromParams(sac.ExportPolicy());
  std::mt19937_64 prng(5);
  const double learned =
      MeanReturn([&](const float* ob, int k) { return pol.Act(ob, k, true, prng); }, 99, 40);
  const double oracle = MeanReturn(
      [&](const float* ob, int k) {
        std::array<float, 4> a{};
        for (int j = 0; j < 2; ++j) a[j] = std::clamp((kGoal[k][j] - ob[j]) / kSpeed, -1.f, 1.f);
        return a;
      },
      99, 40);
  const double random = MeanReturn(
      [&](const float*, int) {
        std::array<float, 4> a{};
        for (float& v : a) v = 2.f * nn::Uniform01(prng) - 1.f;
        return a;
      },
      99, 40);
  RecordProperty("learned_return", std::to_string(learned));
  RecordProperty("oracle_return", std::to_string(oracle));
  std::printf("returns: learned %.3f oracle %.3f random %.3f\n", learned, oracle, random);
  // near-optimal: within 15% of the oracle's (negative) return
  EXPECT_GT(learned, oracle * 1.15) << "random " << random;
}

}  // namespace
}  // namespace mtq::rl
