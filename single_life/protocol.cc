#include "single_life/protocol.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "core/json.h"
#include "core/nn/gemm.h"
#include "core/process.h"
#include "google/protobuf/text_format.h"
#include "single_life/distributed.h"
#include "storage/life_result.h"

namespace mtq::single_life {
namespace fs = std::filesystem;

bool operator==(const LifeSpec& a, const LifeSpec& b) {
  return a.task == b.task && a.seed == b.seed && a.mask_goal == b.mask_goal;
}

uint64_t LifeSeed(uint64_t run_seed, uint64_t trial) { return run_seed * 100000 + trial; }

std::vector<LifeSpec> GridLives(const std::vector<std::string>& tasks, uint64_t trials,
                                uint64_t run_seed, const std::vector<bool>& maskings) {
  std::vector<LifeSpec> out;
  for (uint64_t trial = 0; trial < trials; ++trial)
    for (bool mask : maskings)
      for (const auto& t : tasks) out.push_back({t, LifeSeed(run_seed, trial), mask});
  return out;
}

bool ParseShard(const std::string& text, int* index, int* count) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) return false;
  try {
    size_t a = 0, b = 0;
    const int i = std::stoi(text.substr(0, slash), &a);
    const int n = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1 || n < 1 || i < 0 || i >= n) return false;
    *index = i;
    *count = n;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::vector<LifeSpec> ShardOf(const std::vector<LifeSpec>& lives, int index, int count) {
  std::vector<LifeSpec> out;
  for (size_t i = static_cast<size_t>(index); i < lives.size(); i += static_cast<size_t>(count))
    out.push_back(lives[i]);
  return out;
}

std::string ResultFileName(int index, int count) {
  if (count <= 1) return "lives.jsonl";
  return "lives-" + std::to_string(index) + "-of-" + std::to_string(count) + ".jsonl";
}

namespace {

// RUN/results/lives*.jsonl, sorted by name, so that "first wins" is the same
// on every reader.
std::vector<fs::path> ResultFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("lives", 0) == 0 && e.path().extension() == ".jsonl")
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::map<std::string, std::string> ReadResultRows(const fs::path& results_dir) {
  std::map<std::string, std::string> rows;
  for (const fs::path& file : ResultFiles(results_dir)) {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      const std::string key = storage::ResultKey(line);
      if (!key.empty()) rows.emplace(key, line);
    }
  }
  return rows;
}

void CheckRowsMatch(const std::map<std::string, std::string>& rows, const RowSetup& setup,
                    const fs::path& results_dir) {
  for (const auto& [key, line] : rows) {
    const Json row = ParseJson(line);
    const auto mismatch = [&](const std::string& field, const std::string& has,
                              const std::string& wants) {
      throw std::runtime_error(results_dir.string() + ": the row of " + key + " has " + field +
                               " " + has + ", this run " + wants +
                               ": one run folder holds one experiment; use another --run-dir");
    };
    if (!row.contains("prior") || !row.contains("max_steps") || !row.contains("reward_scale"))
      mismatch("no prior, max_steps or reward_scale", "(an older row)", "records them");
    const std::string prior = row["prior"].is_string() ? row["prior"].get<std::string>() : "";
    // Distributed rows carry no checksum (the life's actor never reads the prior files).
    if (!prior.empty() && prior != setup.prior) mismatch("prior", prior, setup.prior);
    if (!row["max_steps"].is_number_unsigned() ||
        row["max_steps"].get<uint64_t>() != setup.max_steps)
      mismatch("max_steps", row["max_steps"].dump(), std::to_string(setup.max_steps));
    if (!row["reward_scale"].is_number() ||
        std::fabs(row["reward_scale"].get<double>() - setup.reward_scale) > 1e-6)
      mismatch("reward_scale", row["reward_scale"].dump(), std::to_string(setup.reward_scale));
    const std::string precision = row.contains("precision") && row["precision"].is_string()
                                      ? row["precision"].get<std::string>()
                                      : "fp32";
    if (precision != setup.precision) mismatch("precision", precision, setup.precision);
  }
}

namespace {

// The key of a screened candidate's row: the frozen prior's life.
std::string FrozenKey(const LifeSpec& l, const std::string& novelty) {
  return storage::ResultKey(l.task, config::SingleLifeConfig::MT_SAC_FROZEN, l.mask_goal, l.seed,
                            novelty);
}

}  // namespace

HardLives HardLivesFromRows(const std::vector<LifeSpec>& candidates,
                            const std::map<std::string, std::string>& rows,
                            const std::string& novelty, const RowSetup& setup) {
  HardLives h;
  h.prior = setup.prior;
  h.novelty = novelty;
  h.max_steps = setup.max_steps;
  for (const LifeSpec& c : candidates) {
    const std::string key = FrozenKey(c, novelty);
    const auto it = rows.find(key);
    if (it == rows.end()) throw std::runtime_error("no frozen row for " + key);
    const Json row = ParseJson(it->second);
    ++h.screened[c.task];
    h.failed[c.task];  // a task the prior never fails is listed with 0
    if (!row.value("success", false)) {
      ++h.failed[c.task];
      h.lives.push_back(c);
    }
  }
  h.lives = RoundRobin(h.lives);
  return h;
}

void WriteHardLives(const std::string& path, const HardLives& h) {
  Json header{{"hard_lives", 1},          {"prior", h.prior},       {"novelty", h.novelty},
              {"max_steps", h.max_steps}, {"screened", h.screened}, {"failed", h.failed},
              {"lives", h.lives.size()}};
  std::string text = JsonText(header) + "\n";
  for (const LifeSpec& l : h.lives)
    text += JsonText(
                Json{{"task", l.task}, {"seed", l.seed}, {"masking", l.mask_goal ? "on" : "off"}}) +
            "\n";
  const std::string error = WriteFileAtomically(path, {text});
  if (!error.empty()) throw std::runtime_error(error);
}

namespace {

// One line of a hard-life file into *out; std::runtime_error says what is wrong.
void ParseHardLifeLine(const Json& j, bool is_header, HardLives* out) {
  HardLives& h = *out;
  const auto bad = [](const std::string& what) { throw std::runtime_error(what); };
  {  // a header, else a life
    if (is_header) {
      if (j.value("hard_lives", 0) != 1) bad("no hard-life header ({\"hard_lives\": 1, ...})");
      if (!j.contains("prior") || !j["prior"].is_string()) bad("header: no prior checksum");
      if (!j.contains("max_steps") || !j["max_steps"].is_number_unsigned())
        bad("header: no max_steps");
      h.prior = j["prior"].get<std::string>();
      h.novelty = j.value("novelty", std::string("layout"));
      h.max_steps = j["max_steps"].get<uint64_t>();
      for (const char* field : {"screened", "failed"}) {
        if (!j.contains(field) || !j[field].is_object()) bad(std::string("header: no ") + field);
        for (const auto& [task, count] : j[field].items()) {
          if (!count.is_number_unsigned()) bad(std::string("header: ") + field + "." + task);
          (field[0] == 's' ? h.screened : h.failed)[task] = count.get<int>();
        }
      }
      return;
    }
    if (!j.contains("task") || !j["task"].is_string()) bad("no task");
    if (!j.contains("seed") || !j["seed"].is_number_unsigned()) bad("no seed");
    const std::string masking =
        j.contains("masking") && j["masking"].is_string() ? j["masking"].get<std::string>() : "";
    if (masking != "on" && masking != "off") bad("masking must be \"on\" or \"off\"");
    h.lives.push_back({j["task"].get<std::string>(), j["seed"].get<uint64_t>(), masking == "on"});
  }
}

}  // namespace

HardLives ReadHardLives(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the hard-life file");
  HardLives h;
  std::string line;
  int n = 0;
  bool header = false;
  const auto bad = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(n) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const Json j = ParseJson(line);
    if (!j.is_object()) bad("not a JSON object");
    try {
      ParseHardLifeLine(j, !header, &h);
    } catch (const std::exception& e) {
      bad(e.what());
    }
    header = true;
  }
  if (!header) bad("empty");
  return h;
}

std::vector<LifeSpec> FirstPerTask(const std::vector<LifeSpec>& lives, int per_task) {
  if (per_task <= 0) return lives;
  std::map<std::string, int> taken;
  std::vector<LifeSpec> out;
  for (const LifeSpec& l : lives)
    if (taken[l.task]++ < per_task) out.push_back(l);
  return out;
}

std::vector<LifeSpec> RoundRobin(const std::vector<LifeSpec>& lives) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<LifeSpec>> by_task;
  for (const LifeSpec& l : lives) {
    if (!by_task.count(l.task)) order.push_back(l.task);
    by_task[l.task].push_back(l);
  }
  std::vector<LifeSpec> out;
  for (size_t rank = 0; out.size() < lives.size(); ++rank)
    for (const auto& t : order)
      if (rank < by_task[t].size()) out.push_back(by_task[t][rank]);
  return out;
}

int RunProtocol(const ProtocolRun& o, std::ostream& out) {
  const config::SingleLifeConfig& sl = o.config.single_life();
  nn::GemmBackend gemm;
  std::string why;
  if (!nn::GemmForPrecision(sl.precision(), &gemm, &why))
    throw std::runtime_error("single_life.precision: " + why);
  nn::SetGemmBackend(gemm);
  spdlog::info("the learners' products: {}", why);
  const RowSetup setup{o.prior->checksum, sl.max_steps(), LifeRewardScale(sl, o.prior->checkpoint),
                       nn::GemmPrecision(gemm)};
  spdlog::info("every learner trains at reward scale {} (the prior's)", setup.reward_scale);
  const fs::path results = fs::path(o.run_dir) / "results";
  fs::create_directories(results);
  const fs::path file = results / ResultFileName(o.shard, o.shards);
  const std::map<std::string, std::string> done = ReadResultRows(results);
  CheckRowsMatch(done, setup, results);

  const std::vector<LifeSpec> mine = ShardOf(o.lives, o.shard, o.shards);
  const size_t total = mine.size() * o.methods.size();
  size_t index = 0, ran = 0, skipped = 0;
  for (const LifeSpec& life : mine) {
    const std::string& t = life.task;
    const uint64_t seed = life.seed;
    const bool mask = life.mask_goal;
    for (storage::Method m : o.methods) {
      ++index;
      if (mtq::StopRequested()) return 130;
      const std::string key = storage::ResultKey(
          t, m, mask, seed, sl.novelty(), storage::RewardName(m, sl.add_env_reward()),
          m == config::SingleLifeConfig::MT_SAC_FROZEN ? sl.frozen_action_salt() : 0);
      if (done.count(key)) {
        ++skipped;
        continue;
      }
      if (o.plan_distributed) {
        if (!RunsDistributed(m)) {  // the launcher runs it lockstep
          out << mtq::JsonText(mtq::Json{{"lockstep_method", storage::MethodName(m)}}) << std::endl;
          ++skipped;
          continue;
        }
        const fs::path dir =
            fs::path(o.run_dir) / "lives" / LifeDirName(t, m, mask, seed, sl.novelty());
        fs::create_directories(dir);
        const auto life_cfg =
            DistributedLifeConfig(o.config, t, m, mask, seed, o.prior_dir, &o.prior->checkpoint);
        std::string text;
        google::protobuf::TextFormat::PrintToString(life_cfg, &text);
        std::ofstream life_file((dir / "life.pbtxt").string());
        life_file << "# One distributed single life, written by mtq-single-life "
                     "--plan-distributed.\n"
                  << text;
        life_file.close();
        if (!life_file) throw std::runtime_error("cannot write " + (dir / "life.pbtxt").string());
        out << mtq::JsonText(mtq::Json{{"key", key},
                                       {"config", (dir / "life.pbtxt").string()},
                                       {"run_dir", (dir / "run").string()}})
            << std::endl;
        ++ran;
        continue;
      }
      LifeOptions life_options;
      life_options.config = o.config;
      life_options.task = t;
      life_options.method = m;
      life_options.mask_goal = mask;
      life_options.seed = seed;
      life_options.prior = o.prior;
      life_options.progress_every = o.progress_every;
      life_options.progress = [&](uint64_t steps, uint64_t updates) {
        spdlog::info("{}: {} steps, {} SAC updates", key, steps, updates);
      };
      const storage::LifeResult r = RunLife(life_options);
      const std::string error = storage::AppendResultLine(file.string(), storage::ResultJson(r));
      if (!error.empty()) throw std::runtime_error(error);
      ++ran;
      out << "[" << index << "/" << total << "] " << t << " " << storage::MethodName(m)
          << " masking " << (mask ? "on" : "off") << " seed " << seed << ": "
          << (r.success ? "success after " + std::to_string(r.steps) + " steps"
                        : "no success in " + std::to_string(r.steps) + " steps")
          << " (" << r.wall_s << " s)" << std::endl;
    }
  }
  if (o.screen) {
    // Every shard's rows: the hard-life file needs all candidates.
    const auto rows = ReadResultRows(results);
    size_t have = 0;
    for (const auto& l : o.lives) have += rows.count(FrozenKey(l, sl.novelty()));
    // One writer: the unsharded pass that follows the shards (launch/mtq --jobs).
    if (have < o.lives.size() || o.shards > 1) {
      out << "screen: " << have << " of " << o.lives.size()
          << " candidates screened; an unsharded run writes the hard-life file "
             "once every shard is done"
          << std::endl;
      return 0;
    }
    const HardLives hard = HardLivesFromRows(o.lives, rows, sl.novelty(), setup);
    WriteHardLives(o.hard_lives, hard);
    for (const auto& [task, n] : hard.screened)
      out << "screen: " << task << ": the frozen prior fails " << hard.failed.at(task) << " of "
          << n << " lives in " << sl.max_steps() << " steps" << std::endl;
    out << "screen: " << hard.lives.size() << " hard lives -> " << o.hard_lives << std::endl;
    return 0;
  }
  if (o.plan_distributed) return 0;
  out << "done: " << ran << " lives run, " << skipped << " already in " << results.string()
      << std::endl;
  return 0;
}

}  // namespace mtq::single_life
