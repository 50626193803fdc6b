#include "actor/episode_counters.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"

namespace mtq::actor {
namespace {
constexpr const char* kMagic = "mtq-actor-episodes-v1";
}  // namespace

std::string EpisodeCountersPath(const std::string& run_dir, uint32_t actor_id) {
  return (std::filesystem::path(run_dir) / "actor_log" /
          ("actor-" + std::to_string(actor_id) + ".episodes"))
      .string();
}

std::string WriteEpisodeCounters(const std::string& path,
                                 const std::vector<EpisodeCounter>& counters) {
  std::ostringstream out;
  out << kMagic << '\n';
  for (const auto& c : counters) {
    out << c.task_id << ' ' << c.episodes << ' ' << c.seed_counter << '\n';
  }
  return WriteFileAtomically(path, {out.str()}, Durability::kKillSafe);
}

std::vector<EpisodeCounter> ReadEpisodeCounters(const std::string& path, std::string* error) {
  error->clear();
  std::ifstream in(path);
  if (!in) return {};
  std::string line;
  if (!std::getline(in, line) || line != kMagic) {
    *error = path + ": not an episode counter file (no " + kMagic + " line)";
    return {};
  }
  std::vector<EpisodeCounter> counters;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream fields(line);
    EpisodeCounter c;
    int64_t episodes = -1, seed_counter = -1;  // signed: "-1" must not wrap into a uint
    std::string rest;
    if (!(fields >> c.task_id >> episodes >> seed_counter) || (fields >> rest) || c.task_id < 0 ||
        episodes < 0 || episodes > UINT32_MAX || seed_counter < 0) {
      *error = path + ":" + std::to_string(line_no) + ": malformed counter line \"" + line + "\"";
      return {};
    }
    c.episodes = static_cast<uint32_t>(episodes);
    c.seed_counter = static_cast<uint64_t>(seed_counter);
    counters.push_back(c);
  }
  return counters;
}

}  // namespace mtq::actor
