#include "tasks/demonstrations.h"

#include <algorithm>
#include <random>

#include "core/nn/random.h"

namespace mtq::tasks {

DemoStats CollectDemonstrations(std::string_view name, const TaskOptions& task_options,
                                const DemoOptions& options, Batch* out) {
  auto task = MakeTask(name, task_options);
  auto expert = MakeScriptedPolicy(name);
  DemoStats stats;
  const uint64_t task_salt = static_cast<uint64_t>(task->id()) * 0x9E3779B97F4A7C15ull;
  for (int e = 0; e < options.episodes; ++e) {
    const uint64_t seed = options.seed * 1000003ull + task_salt + static_cast<uint64_t>(e);
    std::mt19937_64 noise(seed ^ 0x64656d6fULL);
    task->Reset(seed);
    expert->Reset();
    bool success = false;
    for (;;) {
      const Observation obs = task->observation();
      Action a = expert->Act(obs);
      if (options.action_noise > 0) {
        float eps[kActDim];
        nn::FillNormal(noise, eps, kActDim);  // portable across standard libraries
        for (int j = 0; j < kActDim; ++j)
          a[j] = std::clamp(a[j] + options.action_noise * eps[j], -1.f, 1.f);
      }
      const StepResult r = task->Step(a);
      if (r.unstable) break;  // the physics was reset: the step is not a transition
      const size_t i = static_cast<size_t>(out->size);
      out->Resize(out->size + 1);
      std::copy(obs.begin(), obs.end(), out->obs.begin() + i * kObsDim);
      std::copy(a.begin(), a.end(), out->action.begin() + i * kActDim);
      out->reward[i] = r.reward;
      const Observation& next = task->observation();
      std::copy(next.begin(), next.end(), out->next_obs.begin() + i * kObsDim);
      out->terminal[i] = 0;
      out->task[i] = task->id();
      ++stats.transitions;
      success = success || r.success;
      if (r.truncated) break;
    }
    ++stats.episodes;
    if (success) ++stats.successes;
  }
  return stats;
}

}  // namespace mtq::tasks
