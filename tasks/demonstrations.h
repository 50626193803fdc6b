// Demonstrations: episodes of the scripted experts as transitions, the data
// of the replay server's demo table (RLPD / MoDem style, sampled at a fixed
// share of every learner batch).
#ifndef MTQ_TASKS_DEMONSTRATIONS_H_
#define MTQ_TASKS_DEMONSTRATIONS_H_

#include <cstdint>
#include <string_view>

#include "core/batch.h"
#include "tasks/task.h"

namespace mtq::tasks {

struct DemoOptions {
  int episodes = 10;  // per task
  uint64_t seed = 1;  // episode e of task t resets with a seed derived from (seed, t, e)
  // Gaussian noise (std) on the expert's actions, clipped to [-1, 1]: it widens
  // the states the demos cover. The executed (noisy) action is the one stored.
  float action_noise = 0.1f;
};

struct DemoStats {
  int episodes = 0;
  int successes = 0;  // episodes with a success at some step
  int64_t transitions = 0;
};

// `options.episodes` full episodes (options of the task: layout kind, episode
// length, masking) of the task's scripted expert, appended to *out.
// Episodes end by truncation, so every stored transition has terminal = 0;
// Batch::task is the task's registry id (as the actors send).
DemoStats CollectDemonstrations(std::string_view task, const TaskOptions& task_options,
                                const DemoOptions& options, Batch* out);

}  // namespace mtq::tasks

#endif  // MTQ_TASKS_DEMONSTRATIONS_H_
