// An actor's per-task episode counters and its env-step count, kept in its
// run folder so that a restarted actor (a killed one, or the next leg of a
// long pretraining) continues the expert-mixing schedule, the eval cadence,
// the per-episode reset seeds, actor.random_steps and actor.max_env_steps
// where they stood instead of at 0.
#ifndef MTQ_ACTOR_EPISODE_COUNTERS_H_
#define MTQ_ACTOR_EPISODE_COUNTERS_H_

#include <cstdint>
#include <string>
#include <vector>

namespace mtq::actor {

struct EpisodeCounter {
  int task_id = 0;
  uint32_t episodes = 0;      // finished episodes: the next one's index
  uint64_t seed_counter = 0;  // resets done: the next reset's seed offset
};

struct EpisodeCounters {
  // Training env steps taken, less those of the episodes a restart redoes.
  uint64_t env_steps = 0;
  std::vector<EpisodeCounter> tasks;
};

// One env's place in its schedule, as the actor holds it.
struct EnvProgress {
  int task_id = 0;
  uint32_t episodes = 0;          // finished episodes
  uint64_t seed_counter = 0;      // resets done, the current episode's included
  uint64_t steps_in_episode = 0;  // of the current episode, so far
  bool eval_episode = false;      // an eval episode's steps are not training steps
};

// The counters to save with `env_steps` training steps taken. `finished` is
// the index of the env that has just ended an episode (before its next
// reset); every other env is mid-episode and a restart redoes its episode,
// so that episode's seed is given back and its training steps are not
// counted. kBudgetSpent: max_env_steps is reached, nothing will be redone and
// every step counts.
constexpr int kBudgetSpent = -1;
EpisodeCounters CountersBetweenEpisodes(uint64_t env_steps, const std::vector<EnvProgress>& envs,
                                        int finished);

// <run_dir>/actor_log/actor-<id>.episodes
std::string EpisodeCountersPath(const std::string& run_dir, uint32_t actor_id);

// A state::EpisodeCounters in Protobuf text format (idl/state.proto),
// replaced atomically (a kill cannot tear it; no fsync, it is rewritten at
// every episode end). The folder must exist (the actor creates it once at
// start). Returns "" or what failed.
std::string WriteEpisodeCounters(const std::string& path, const EpisodeCounters& counters);
// Empty (zero) for a missing file; for a malformed one too, with *error set
// (a corrupt file must not stop the actor: it starts the schedule afresh).
// The plain-text files of earlier builds still read ("mtq-actor-episodes-v2",
// and v1, without env_steps, as env_steps 0).
EpisodeCounters ReadEpisodeCounters(const std::string& path, std::string* error);

}  // namespace mtq::actor

#endif  // MTQ_ACTOR_EPISODE_COUNTERS_H_
