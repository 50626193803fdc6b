// The distributed single life's acting process (mtq-life-actor, role
// "actor" in the life's cluster, actor.single_life): one life of one task
// from the nominal layout moved by the novelty, acting with the newest policy
// the learner has sent (the prior first, then its online updates), every
// transition to the replay server (and, with a discriminator, a copy on
// mtq/life_transitions), and at the end the life's row in
// <run_dir>/results/lives.jsonl.
#ifndef MTQ_SINGLE_LIFE_LIFE_ACTOR_H_
#define MTQ_SINGLE_LIFE_LIFE_ACTOR_H_

#include <atomic>
#include <memory>
#include <random>
#include <string>

#include "acting/acting_inputs.h"
#include "acting/transition_publisher.h"
#include "core/dds.h"
#include "core/process.h"
#include "core/wire_codec.h"
#include "tasks/task.h"

namespace mtq::single_life {

class LifeActorService {
 public:
  // Throws ConfigError (file, line, field) for a config that is not one life.
  explicit LifeActorService(ProcessContext& ctx);
  ~LifeActorService();
  int Run();  // the life (or until a stop), then its row

 private:
  bool Stopping() const { return StopRequested() || (inputs_ && inputs_->stop_requested()); }
  std::string Counters() const;

  ProcessContext& ctx_;
  dds::Identity who_;
  std::unique_ptr<tasks::Task> task_;
  std::mt19937_64 rng_;
  std::atomic<uint64_t> env_steps_{0};

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<acting::ActingInputs> inputs_;  // the policy and stop commands
  // mtq/transitions, and with a discriminator the same batches on
  // mtq/life_transitions.
  std::unique_ptr<acting::DdsBatchChannel> transitions_, life_channel_;
  std::unique_ptr<acting::TransitionPublisher> publisher_;
  std::unique_ptr<dds::StatusReporter> status_;
};

}  // namespace mtq::single_life

#endif  // MTQ_SINGLE_LIFE_LIFE_ACTOR_H_
