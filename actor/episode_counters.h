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

// <run_dir>/actor_log/actor-<id>.episodes
std::string EpisodeCountersPath(const std::string& run_dir, uint32_t actor_id);

// Text ("mtq-actor-episodes-v2", "env_steps N", then one "task_id episodes
// seed_counter" line per task), replaced atomically (a kill cannot tear it;
// no fsync, it is rewritten at every episode end). The folder must exist (the
// actor creates it once at start). Returns "" or what failed.
std::string WriteEpisodeCounters(const std::string& path, const EpisodeCounters& counters);
// Empty (zero) for a missing file; for a malformed one too, with *error set
// (a corrupt file must not stop the actor: it starts the schedule afresh).
// A v1 file (session-6 run folders, no env_steps line) reads with env_steps 0.
EpisodeCounters ReadEpisodeCounters(const std::string& path, std::string* error);

}  // namespace mtq::actor

#endif  // MTQ_ACTOR_EPISODE_COUNTERS_H_
