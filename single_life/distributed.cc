#include "single_life/distributed.h"

#include <filesystem>
#include <stdexcept>

#include "rl/sac.h"
#include "single_life/life.h"
#include "tasks/task.h"

namespace mtq::single_life {

using SL = mtq::config::SingleLifeConfig;

bool RunsDistributed(storage::Method m) {
  return m == SL::MT_QWALE || m == SL::MT_SAC_FINETUNE || m == SL::MT_QWALE_ENV_REWARD;
}

std::string LifeDirName(const std::string& task, storage::Method m, bool mask_goal, uint64_t seed,
                        const std::string& novelty) {
  return task + "_" + storage::MethodName(m) + "_" + (mask_goal ? "on" : "off") + "_" +
         std::to_string(seed) + (novelty == tasks::kSeedNovelty ? "" : "_" + novelty);
}

mtq::config::RunConfig DistributedLifeConfig(const mtq::config::RunConfig& base,
                                             const std::string& task, storage::Method method,
                                             bool mask_goal, uint64_t seed,
                                             const std::string& prior_dir,
                                             const mtq::ckpt::Checkpoint* prior_checkpoint) {
  if (!RunsDistributed(method))
    throw std::invalid_argument(storage::MethodName(method) +
                                " has no distributed mode (run it lockstep)");
  if (base.single_life().own_task_share() >= 0)
    throw std::invalid_argument(
        "single_life.own_task_share is for lockstep lives; the distributed mode samples uniformly");
  const int tid = mtq::tasks::TaskId(task);
  if (tid < 0 || tid >= static_cast<int>(base.sac().num_tasks()))
    throw std::invalid_argument("task " + task + " is unknown or outside sac.num_tasks");
  namespace fs = std::filesystem;
  const std::string dataset = (fs::path(prior_dir) / "prior.mtqd").string();
  const std::string checkpoint = (fs::path(prior_dir) / "checkpoint.bin").string();
  const bool qwale = storage::UsesDiscriminator(method);
  const SL& sl = base.single_life();

  mtq::config::RunConfig c;
  c.set_run_id("life-" + LifeDirName(task, method, mask_goal, seed, sl.novelty()));
  c.set_seed(base.seed() * 1000003 + seed);
  *c.mutable_dds() = base.dds();
  c.mutable_dds()->clear_participant_id();  // each of the life's processes gets its own
  // And its own certificate (role-id); the planner's is not theirs.
  if (c.dds().has_security()) c.mutable_dds()->mutable_security()->clear_identity();
  auto* cluster = c.mutable_cluster();
  for (const char* role : {"replay", "learner", "discriminator", "actor"}) {
    if (!qwale && std::string(role) == "discriminator") continue;
    cluster->add_process()->set_role(role);
  }
  *c.mutable_env() = base.env();
  c.mutable_env()->clear_tasks();
  c.mutable_env()->add_tasks(task);
  c.mutable_env()->set_mask_goal(mask_goal);
  if (c.env().novelty_radius() <= 0) {
    c.mutable_env()->set_novelty_radius(mtq::tasks::kSeedNoveltyRadius);
  }
  // The learner starts from the prior's checkpoint: build it the way the prior was built.
  *c.mutable_sac() = prior_checkpoint != nullptr
                         ? mtq::rl::WithArchitectureOf(*prior_checkpoint, base.sac())
                         : base.sac();
  *c.mutable_discriminator() = base.discriminator();
  c.mutable_discriminator()->set_life_task(tid);
  if (qwale) c.mutable_discriminator()->set_prior_checkpoint(checkpoint);
  *c.mutable_single_life() = sl;
  c.mutable_single_life()->clear_methods();
  c.mutable_single_life()->add_methods(method);
  c.mutable_single_life()->set_trial_seed(seed);
  c.mutable_single_life()->set_prior_dir(prior_dir);
  // The learner relabels as the method and single_life.add_env_reward say (rl::EnvRewardOf),
  // at the prior's reward scale, as fine-tune's SAC scales r_env.
  if (prior_checkpoint != nullptr) {
    const float scale = LifeRewardScale(sl, *prior_checkpoint);
    c.mutable_single_life()->set_reward_scale(scale);
    c.mutable_sac()->set_reward_scale(scale);
  }

  auto* r = c.mutable_replay();
  r->set_prior_dataset(dataset);
  r->set_capacity_per_task(static_cast<uint32_t>(std::max<uint64_t>(sl.max_steps(), 1000)));
  r->set_min_size_to_sample(std::max<uint32_t>(1, sl.learning_starts()));
  r->set_persist(false);  // a retried life starts from the prior, not from a half life
  // One update of batch_size per env step; the slack lets the learner run a
  // few batches ahead of or behind the actor.
  r->set_samples_per_insert(static_cast<float>(base.sac().batch_size()));
  r->set_error_buffer(static_cast<float>(base.sac().batch_size()) * 8);

  auto* l = c.mutable_learner();
  l->set_sample_table("uniform");  // lockstep's buffer: uniform over prior ∪ online
  l->set_init_checkpoint(checkpoint);
  l->set_qwale_reward(qwale);
  // Every 5 updates: ~20 Hz of 320 KB weights, a few ms behind at worst.
  l->set_publish_every_updates(5);
  l->set_checkpoint_every_updates(10000);
  l->set_prefetch_batches(2);

  auto* a = c.mutable_actor();
  a->set_single_life(true);
  a->set_transitions_per_message(5);
  a->set_eval_every_episodes(0);
  return c;
}

}  // namespace mtq::single_life
