#include "actor/episode_counters.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/text_proto.h"
#include "idl/state.pb.h"

namespace mtq::actor {
namespace {
constexpr const char* kHeader = "mtq actor episode counters (idl/state.proto EpisodeCounters)";
// The first lines of the plain-text files earlier builds wrote.
constexpr const char* kMagicV2 = "mtq-actor-episodes-v2";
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
  state::EpisodeCounters m;
  m.set_env_steps(counters.env_steps);
  for (const auto& c : counters.tasks) {
    auto* t = m.add_task();
    t->set_task_id(c.task_id);
    t->set_episodes(c.episodes);
    t->set_seed_counter(c.seed_counter);
  }
  return WriteFileAtomically(path, {TextProto(m, kHeader)}, Durability::kKillSafe);
}

namespace {

// The plain-text files of earlier builds: the magic line, "env_steps N" (v2
// only), then one "task_id episodes seed_counter" line per task.
EpisodeCounters ReadPlainText(std::istream& in, const std::string& magic, const std::string& path,
                              std::string* error) {
  EpisodeCounters counters;
  std::string line;
  int line_no = 1;
  if (magic == kMagicV2) {
    ++line_no;
    std::string key, rest;
    int64_t env_steps = -1;  // signed: "-1" must not wrap into a uint
    std::istringstream fields;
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

}  // namespace

EpisodeCounters ReadEpisodeCounters(const std::string& path, std::string* error) {
  error->clear();
  std::ifstream in(path);
  if (!in) return {};
  std::string first;
  std::getline(in, first);
  if (first == kMagicV1 || first == kMagicV2) return ReadPlainText(in, first, path, error);
  std::stringstream text;
  text << first << '\n' << in.rdbuf();
  state::EpisodeCounters m;
  *error = ParseTextProto(text.str(), path, &m);
  if (!error->empty()) return {};
  EpisodeCounters counters;
  counters.env_steps = m.env_steps();
  for (const auto& t : m.task()) {
    if (t.task_id() < 0) {
      *error = path + ": task_id " + std::to_string(t.task_id()) + " is negative";
      return {};
    }
    counters.tasks.push_back({t.task_id(), t.episodes(), t.seed_counter()});
  }
  return counters;
}

}  // namespace mtq::actor
