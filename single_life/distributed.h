// The distributed (asynchronous) single life: one life as a small DDS cluster
// of real processes instead of the in-process lockstep runner.
//
//   replay         prior table = the prior dataset (goals masked with the life),
//                  online table = the life's transitions; the learner samples
//                  "uniform" (every item of prior ∪ online alike) under a
//                  samples-per-insert limiter of one batch per env step once
//                  learning_starts transitions exist (the UTD of the lockstep).
//   learner        starts from the prior checkpoint; MT-QWALE trains on the
//                  discriminator's reward (learner.qwale_reward).
//   discriminator  MT-QWALE only: frozen prior critic for the baseline, the
//                  life task's off-task weighting.
//   actor          mtq-life-actor (actor.single_life, life_actor.h): the one
//                  life, then its result row.
//
// Actor and learner run concurrently: the actor acts with whatever policy
// version has arrived, so a life is not reproducible step for step (that is
// what lockstep mode is for); in exchange it uses both cores.
//
// Where it differs from lockstep (single_life/life.h), by design:
//   - the SAC buffer holds the whole prior dataset, not lockstep's
//     single_life.prior_transitions share of each task (ship a trimmed
//     prior: mtq-prior --keep-per-task);
//   - the learner publishes every 5 updates (lockstep_k is lockstep's);
//   - the learner waits for the first discriminator (lockstep trains from
//     learning_starts with the untrained D); D starts at min_online (512) and
//     publishes every update, so by learning_starts (1,000) it exists;
//   - D makes at most one update per online transition it has seen (lockstep:
//     exactly one per env step), and b comes from the newest transition D has
//     received, which may trail the actor by a batch (5 transitions).
#ifndef MTQ_SINGLE_LIFE_DISTRIBUTED_H_
#define MTQ_SINGLE_LIFE_DISTRIBUTED_H_

#include <string>

#include "idl/checkpoint.pb.h"
#include "idl/config.pb.h"
#include "storage/life_result.h"

namespace mtq::single_life {

// Methods the distributed mode runs: MT-QWALE (with or without the env
// reward) and MT-SAC fine-tune. (Frozen does not learn, so lockstep already is
// its distributed result.)
bool RunsDistributed(storage::Method m);

// The cluster config of one life, derived from the single-life config `base`
// (env, sac, discriminator, single_life, dds). prior_dir holds prior.mtqd and
// checkpoint.bin. Throws std::invalid_argument for a method !RunsDistributed
// or a task outside base.sac.num_tasks.
// prior_checkpoint (the one in prior_dir, when the caller has it loaded): the
// learner's networks are built as the prior's were (rl::WithArchitectureOf).
mtq::config::RunConfig DistributedLifeConfig(
    const mtq::config::RunConfig& base, const std::string& task, storage::Method method,
    bool mask_goal, uint64_t seed, const std::string& prior_dir,
    const mtq::ckpt::Checkpoint* prior_checkpoint = nullptr);

// A file-name-safe form of ResultKey: "drawer-close_mt-qwale_off_100000".
std::string LifeDirName(const std::string& task, storage::Method m, bool mask_goal, uint64_t seed,
                        const std::string& novelty);

}  // namespace mtq::single_life

#endif  // MTQ_SINGLE_LIFE_DISTRIBUTED_H_
