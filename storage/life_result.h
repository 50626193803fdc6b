// The result row of one single life, shared by the in-process runner
// (single_life/life.h) and the distributed mode's actor (actor.single_life):
// both write the same JSON line to results/lives.jsonl, which launch/report.py
// reads and a resumed protocol skips by ResultKey.
#ifndef MTQ_STORAGE_LIFE_RESULT_H_
#define MTQ_STORAGE_LIFE_RESULT_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "tasks/novelty.h"
#include "tasks/task.h"

namespace mtq::storage {

using Method = mtq::config::SingleLifeConfig::Method;

// "mt-qwale" | "mt-sac-finetune" | "mt-sac-frozen" | "qwale-single-task" |
// "mt-qwale-env-reward"
std::string MethodName(Method m);
bool ParseMethod(const std::string& name, Method* m);  // accepts the names above
// Whether the method trains a discriminator and relabels rewards with it.
bool UsesDiscriminator(Method m);

struct LifeResult {
  std::string task;
  std::string novelty = mtq::tasks::kSeedNovelty;  // SingleLifeConfig.novelty
  Method method = mtq::config::SingleLifeConfig::MT_QWALE;
  bool mask_goal = false;
  uint64_t seed = 0;
  bool success = false;
  uint64_t steps = 0;  // env steps taken (= steps to success on success)
  double wall_s = 0;
  bool unstable = false;  // the life ended on a physics instability
  uint64_t sac_updates = 0, disc_updates = 0;
  float mean_train_reward = 0;  // mean reward of the last SAC batch (after relabelling)
  float last_disc_loss = 0;
  // What the comparison was made at, so that rows of different setups never
  // pass for one another: the reward scale every learner of the life trains
  // at (its prior's), what the SAC's reward is made of (RewardName), the
  // life's step budget and the prior's checksum (Prior::checksum).
  float reward_scale = 1;
  std::string reward = "env";
  uint64_t max_steps = 0;
  std::string prior;
  uint64_t action_salt = 0;  // single_life.frozen_action_salt of a frozen life, else 0
  std::string precision = "fp32";  // of the learners' products: "fp32" or "bf16"
  std::array<double, 3> object{}, goal{};        // the novel layout
  std::vector<std::array<float, 3>> trajectory;  // tcp every trajectory_stride steps + last
};

// The row's header for `task`, just Reset to `seed` (its novel layout and true
// goal) in the world of `novelty`, with the trajectory's first point.
LifeResult BeginLife(const mtq::tasks::Task& task, Method m, bool mask_goal, uint64_t seed,
                     const std::string& novelty);
// Appends the tcp (end-effector) position to the trajectory.
void RecordTcp(const mtq::tasks::Task& task, LifeResult* r);

// One JSON line (no newline): task, method, masking ("on"/"off"), seed,
// success, steps, steps_to_success (null on failure), wall_s, ... trajectory.
std::string ResultJson(const LifeResult& r);
// Appends one row and its newline to results/lives.jsonl in one write(2),
// so a kill cannot leave half of it; should an earlier row have been cut
// (a full disk), a newline first, so that the new row is a line of its own.
// Returns "" or what failed.
std::string AppendResultLine(const std::string& path, const std::string& json);
// What a method's SAC trains on (the row's "reward"): "none" (frozen: no
// learning), "env" (fine-tune: scale * r_env), "disc+env" (scale * (r_D +
// r_env)), "disc" (scale * r_D: the env reward, and the goal it encodes, left
// out), "disc+unscaled-env" (scale * r_D + r_env, the seed's variant).
std::string RewardName(Method m, bool add_env_reward);

// Key "task|method|masking|seed", with "|novelty" when that is not the
// seed's layout novelty (rows without the field are the seed's) and
// "|disc" for a discriminator-only reward (RewardName "disc"), of a JSON
// line written by ResultJson ("" if the line is not one, or not whole: a
// resumed run redoes a cut row's life).
std::string ResultKey(const std::string& json_line);
std::string ResultKey(const std::string& task, Method m, bool mask_goal, uint64_t seed,
                      const std::string& novelty = mtq::tasks::kSeedNovelty,
                      const std::string& reward = "", uint64_t action_salt = 0);

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_LIFE_RESULT_H_
