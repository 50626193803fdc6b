// An actor's per-task episode counters, kept in its run folder so that a
// restarted actor (a killed one, or the next leg of a long pretraining)
// continues the expert-mixing schedule, the eval cadence and the per-episode
// reset seeds where they stood instead of at episode 0.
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

// <run_dir>/actor_log/actor-<id>.episodes
std::string EpisodeCountersPath(const std::string& run_dir, uint32_t actor_id);

// Text ("mtq-actor-episodes-v1", then one "task_id episodes seed_counter"
// line per task), replaced atomically (a kill cannot tear it; no fsync, it is
// rewritten at every episode end). The folder must exist (the actor creates
// it once at start). Returns "" or what failed.
std::string WriteEpisodeCounters(const std::string& path,
                                 const std::vector<EpisodeCounter>& counters);
// Empty for a missing file; for a malformed one too, with *error set (a
// corrupt file must not stop the actor: it starts the schedule afresh).
std::vector<EpisodeCounter> ReadEpisodeCounters(const std::string& path, std::string* error);

}  // namespace mtq::actor

#endif  // MTQ_ACTOR_EPISODE_COUNTERS_H_
