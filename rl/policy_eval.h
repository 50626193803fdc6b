// Deterministic evaluation of a learned MT-SAC policy on the task suite.
#ifndef MTQ_RL_POLICY_EVAL_H_
#define MTQ_RL_POLICY_EVAL_H_

#include <string>
#include <vector>

#include "rl/sac.h"
#include "tasks/task.h"

namespace mtq::rl {

struct TaskEval {
  std::string task;
  int episodes = 0;
  int successes = 0;
  double mean_return = 0;
  double mean_steps_to_success = -1;  // over successful episodes
};

// `episodes` episodes per task (seeds seed, seed+1, ...; distinct layouts
// only under novelty), full length. Deterministic actions (the mean) repeat
// one rollout at the fixed training layout; stochastic (sampled) actions show
// how reliably the policy solves it.
std::vector<TaskEval> EvaluatePolicy(rl::Policy& policy, const std::vector<std::string>& tasks,
                                     int episodes, uint64_t seed, const tasks::TaskOptions& options,
                                     bool deterministic = true);

std::string EvalTable(const std::vector<TaskEval>& rows);
std::string EvalJson(const std::vector<TaskEval>& rows);

}  // namespace mtq::rl

#endif  // MTQ_RL_POLICY_EVAL_H_
