// Library side of the mtq-tasks CLI: policy evaluation and the benchmark of
// env steps against a raw mj_step loop on the same compiled model.
#ifndef MTQ_TASKS_RUNNER_H_
#define MTQ_TASKS_RUNNER_H_

#include <cstdint>
#include <string>

#include "tasks/task.h"

namespace mtq::tasks {

enum class PolicyKind { kScripted, kRandom };

struct EvalResult {
  std::string task;
  int episodes = 0;
  int successes = 0;  // episodes with success at some step
  double success_rate = 0;
  double mean_return = 0;
  double mean_steps_to_success = -1;  // over successful episodes; -1 if none
  int unstable = 0;                   // episodes ended by an instability
};

// Runs `episodes` episodes with seeds seed, seed + 1, ... Episodes run to
// max_episode_steps, or stop at the first success when stop_on_success.
EvalResult Evaluate(std::string_view task, PolicyKind policy, int episodes, uint64_t seed,
                    const TaskOptions& options, bool stop_on_success = false);

struct BenchResult {
  std::string task;
  int steps = 0;               // env steps per timed run
  double env_steps_per_s = 0;  // Task::Step with the scripted expert's actions
  double raw_steps_per_s = 0;  // frame_skip x mj_step, same model, same controls
  double ratio = 0;            // env / raw
  double ncon_mean = 0;        // mean contacts (sampled at chunk ends)
};

// `repeats` runs of `steps` env steps of the scripted expert, the env and the
// raw loop interleaved in chunks of 50 steps; thread CPU time (one core); for
// each chunk the fastest of the repeats.
BenchResult Bench(std::string_view task, int steps = 2000, int repeats = 5);

// How much of the single life's novelty the random pretraining layouts cover:
// the share of `samples` novelty layouts (radius r, seeds 0..samples-1) whose
// object lies in Meta-World's object range, whose goal lies in its goal range
// (tasks with a free goal; fixtures: 1), and both.
struct LayoutCoverage {
  double object = 0, goal = 0, both = 0;
  double object_distance_median = 0;  // m from the object range (0 inside)
  double object_distance_p90 = 0;
};
LayoutCoverage NoveltyInsideRanges(std::string_view task, float radius, int samples);

}  // namespace mtq::tasks

#endif  // MTQ_TASKS_RUNNER_H_
