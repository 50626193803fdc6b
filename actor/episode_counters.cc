#include "actor/episode_counters.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"

namespace mtq::actor {
namespace {
constexpr const char* kMagic = "mtq-actor-episodes-v2";
constexpr const char* kMagicV1 = "mtq-actor-episodes-v1";  // no env_steps line
}  // namespace

std::string EpisodeCountersPath(const std::string& run_dir, uint32_t actor_id) {
  return (std::filesystem::path(run_dir) / "actor_log" /
          ("actor-" + std::to_string(actor_id) + ".episodes"))
      .string();
}

EpisodeCounters CountersBetweenEpisodes(uint64_t env_steps, const std::vector<EnvProgress>& envs,
                                        int finished) {
  EpisodeCounters counters;
  counters.env_steps = env_steps;
  for (size_t i = 0; i < envs.size(); ++i) {
    const EnvProgress& e = envs[i];
    const bool in_progress = finished != kBudgetSpent && static_cast<int>(i) != finished;
    if (in_progress && !e.eval_episode) {
      counters.env_steps -= std::min(counters.env_steps, e.steps_in_episode);
    }
    counters.tasks.push_back(
        {e.task_id, e.episodes, e.seed_counter - std::min<uint64_t>(e.seed_counter, in_progress)});
  }
  return counters;
}

std::string WriteEpisodeCounters(const std::string& path, const EpisodeCounters& counters) {
  std::ostringstream out;
  out << kMagic << '\n' << "env_steps " << counters.env_steps << '\n';
  for (const auto& c : counters.tasks) {
    out << c.task_id << ' ' << c.episodes << ' ' << c.seed_counter << '\n';
  }
  return WriteFileAtomically(path, {out.str()}, Durability::kKillSafe);
}

EpisodeCounters ReadEpisodeCounters(const std::string& path, std::string* error) {
  error->clear();
  std::ifstream in(path);
  if (!in) return {};
  std::string line;
  if (!std::getline(in, line) || (line != kMagic && line != kMagicV1)) {
    *error = path + ": not an episode counter file (first line \"" + line.substr(0, 40) +
             "\", not " + kMagic + " or " + kMagicV1 + ")";
    return {};
  }
  EpisodeCounters counters;
  int line_no = 1;
  if (line == kMagic) {
    ++line_no;
    std::string key, rest;
    int64_t env_steps = -1;  // signed: "-1" must not wrap into a uint
    std::istringstream fields;
    line.clear();  // a file that ends after the magic line must not quote it
    if (std::getline(in, line)) fields.str(line);
    if (!(fields >> key >> env_steps) || key != "env_steps" || env_steps < 0 || (fields >> rest)) {
      *error = path + ":2: malformed env_steps line \"" + line + "\"";
      return {};
    }
    counters.env_steps = static_cast<uint64_t>(env_steps);
  }
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream fields(line);
    EpisodeCounter c;
    int64_t episodes = -1, seed_counter = -1;
    std::string rest;
    if (!(fields >> c.task_id >> episodes >> seed_counter) || (fields >> rest) || c.task_id < 0 ||
        episodes < 0 || episodes > UINT32_MAX || seed_counter < 0) {
      *error = path + ":" + std::to_string(line_no) + ": malformed counter line \"" + line + "\"";
      return {};
    }
    c.episodes = static_cast<uint32_t>(episodes);
    c.seed_counter = static_cast<uint64_t>(seed_counter);
    counters.tasks.push_back(c);
  }
  return counters;
}

}  // namespace mtq::actor
