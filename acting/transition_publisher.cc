#include "acting/transition_publisher.h"

#include <algorithm>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/wire_codec.h"

namespace mtq::acting {

std::string ActorLogDir(const std::string& run_dir, uint32_t actor_id) {
  return (std::filesystem::path(run_dir) / "actor_log" / ("actor-" + std::to_string(actor_id)))
      .string();
}

std::unique_ptr<DdsBatchChannel> TransitionsChannel(dds::Participant& participant,
                                                    const char* topic) {
  return std::make_unique<DdsBatchChannel>(
      std::make_unique<DdsBatchChannel::WriterType>(participant, topic, "transitions_writer"));
}

PublisherOptions ActorPublisherOptions(const dds::Identity& who, const config::ActorConfig& actor,
                                       const std::string& run_dir) {
  PublisherOptions o;
  o.who = who;
  o.batch_size = static_cast<int>(actor.transitions_per_message());
  o.first_seq = RestartSafeSeqBase();
  if (actor.durable_log()) o.log_dir = ActorLogDir(run_dir, who.id);
  return o;
}

bool DdsBatchChannel::WaitAcknowledged(std::chrono::milliseconds timeout) {
  const auto ms = timeout.count();
  const eprosima::fastrtps::Duration_t d(static_cast<int32_t>(ms / 1000),
                                         static_cast<uint32_t>((ms % 1000) * 1000000));
  return writer_->get()->wait_for_acknowledgments(d) == ReturnCode_t::RETCODE_OK;
}

TransitionPublisher::TransitionPublisher(BatchChannel* channel, PublisherOptions options,
                                         PublisherHooks hooks)
    : channel_(channel), options_(std::move(options)), hooks_(std::move(hooks)) {
  pending_.Resize(options_.batch_size);
  next_transition_seq_ = options_.first_seq;
  batch_seq_ = next_transition_seq_;
  if (options_.log_dir.empty()) {
    incarnation_first_seq_ = seq_end_ = next_transition_seq_;
    return;
  }
  log_ = std::make_unique<storage::BatchLog>(options_.log_dir, kResendBatches);
  uint64_t transitions = 0;
  for (auto& w : log_->Recover()) {
    transitions += w.count();
    // Seqs are time-based, so a new run's are above an old run's; kept so anyway.
    next_transition_seq_ = std::max(next_transition_seq_, w.first_transition_seq() + w.count());
    batch_seq_ = std::max(batch_seq_, w.header().seq());
    recent_.push_back(std::move(w));
  }
  incarnation_first_seq_ = seq_end_ = next_transition_seq_;  // above every logged batch's
  log_recovered_ = recent_.size();
  resend_recovered_ = !recent_.empty();
  if (resend_recovered_) {
    spdlog::info("actor log: {} batches ({} transitions) of an earlier run to resend from {}",
                 recent_.size(), transitions, options_.log_dir);
  }
}

Json TransitionPublisher::CountersJson() const {
  return Json{{"batches_sent", batches_sent()},
              {"first_seq", incarnation_first_seq()},
              {"seq_end", seq_end()},
              {"transitions_sent", transitions_sent()},
              {"write_waits", write_waits()},
              {"batches_resent", resent()},
              {"log_recovered", log_recovered()},
              {"life_write_failures", copy_failures()}};
}

void TransitionPublisher::Add(const float* obs, const float* action, float reward,
                              const float* next_obs, bool terminal, int task) {
  // Full only when a stop cut the last Publish short: this transition is
  // one the next start redoes (its episode counters were not saved past it).
  if (pending_n_ == pending_.size) return;
  const int i = pending_n_++;
  std::copy(obs, obs + kObsDim, pending_.obs.begin() + i * kObsDim);
  std::copy(action, action + kActDim, pending_.action.begin() + i * kActDim);
  pending_.reward[i] = reward;
  std::copy(next_obs, next_obs + kObsDim, pending_.next_obs.begin() + i * kObsDim);
  pending_.terminal[i] = terminal ? 1 : 0;
  pending_.task[i] = task;
  if (pending_n_ == pending_.size) Publish();
}

void TransitionPublisher::Publish() {
  if (pending_n_ == 0) return;
  Batch view = pending_;
  view.size = pending_n_;
  wire::TransitionBatch w;
  dds::FillHeader(options_.who, ++batch_seq_, hooks_.policy_version(), &w.header());
  BatchToWire(view, next_transition_seq_, &w);
  w.incarnation_first_seq(incarnation_first_seq_);
  // Logged first: if the write blocks and the process dies, the next start
  // resends it. Once: a stop that cut the write short leaves it pending, and
  // the final Publish tries it again.
  if (log_ != nullptr && !pending_logged_) log_->Append(w);
  pending_logged_ = true;
  seq_end_ = next_transition_seq_ + static_cast<uint64_t>(pending_n_);
  if (!WriteBatch(w)) return;
  // The copy never blocks the actor (its reader takes at once).
  if (copy_ != nullptr && !copy_->Write(w)) ++copy_failures_;
  recent_.push_back(std::move(w));
  if (recent_.size() > kResendBatches) recent_.pop_front();
  next_transition_seq_ += pending_n_;
  transitions_sent_ += static_cast<uint64_t>(pending_n_);
  pending_n_ = 0;
  pending_logged_ = false;
  ++batches_sent_;
}

bool TransitionPublisher::WriteBatch(wire::TransitionBatch& w) {
  if (channel_->replay_servers() == 0) WaitForReplay();
  // A new batch must not overtake a cut-short resend: it would raise the
  // server's high-water mark above the batches not yet resent.
  if (channel_->total_matches() > seen_matches_ && !ResendRecent()) return false;
  // A false write means the replay server is holding inserts back (flow
  // control) or is gone: wait for it; the batch is never dropped.
  while (!channel_->Write(w)) {
    ++write_waits_;
    if (Stopping()) return false;
    if (hooks_.while_held && channel_->replay_servers() > 0) hooks_.while_held();
    WaitForReplay();
    if (channel_->total_matches() > seen_matches_ && !ResendRecent()) return false;
  }
  return true;
}

bool TransitionPublisher::ResendRecent() {
  const bool first = seen_matches_ == 0;
  seen_matches_ = channel_->total_matches();
  // A first match needs no resend, unless the batches are an earlier run's.
  if ((first && !resend_recovered_) || recent_.empty()) return true;
  spdlog::info("a replay server (re)joined: resending the last {} batches", recent_.size());
  size_t i = 0;
  while (i < recent_.size()) {
    if (channel_->Write(recent_[i])) {
      ++resent_;
      ++i;
      continue;
    }
    if (Stopping()) return false;  // the log keeps them for the next start
    WaitForReplay();
    if (channel_->total_matches() > seen_matches_) {
      // Another server joined while this one was gone: it lacks the batches
      // already resent too.
      seen_matches_ = channel_->total_matches();
      spdlog::info("another replay server joined mid-resend: resending from the first batch");
      i = 0;
    }
  }
  resend_recovered_ = false;
  return true;
}

void TransitionPublisher::WaitForReplay() {
  bool logged = false;
  while (channel_->replay_servers() == 0 && !Stopping()) {
    if (!logged) {
      spdlog::warn("no replay server matched on {}; pausing", dds::kTransitionsTopic);
      logged = true;
      hooks_.set_state("waiting");
    }
    // Until the next match (a monitor may hold the count above 0).
    channel_->WaitForAnotherMatch(std::chrono::milliseconds(200));
  }
  if (logged) {
    spdlog::info("replay server matched; resuming");
    hooks_.set_state("running");
  }
}

void TransitionPublisher::ResendRecoveredIfMatched() {
  if (resend_recovered_ && channel_->replay_servers() > 0) ResendRecent();
}

void TransitionPublisher::Drain(bool wait_all) {
  // Under flow control the server may take a while yet, and leaving loses
  // what it has not acknowledged (until a restart resends the log). Done
  // (max_env_steps): wait while it is matched, 10 min at most (a learner
  // that stopped sampling holds inserts back for good). Stopping: 10 s, inside
  // the launcher's 15 s before SIGKILL; a cluster going down together ends the
  // wait at once, as the replay server leaves.
  const auto until = std::chrono::steady_clock::now() +
                     (wait_all ? std::chrono::seconds(600) : std::chrono::seconds(10));
  while (!channel_->WaitAcknowledged(std::chrono::seconds(1))) {
    if (channel_->replay_servers() == 0 || std::chrono::steady_clock::now() >= until ||
        (wait_all && Stopping())) {
      spdlog::warn("leaving with batches the replay server has not acknowledged{}",
                   log_ != nullptr ? " (the actor log resends them at the next start)" : "");
      return;
    }
  }
}

}  // namespace mtq::acting
