// The plan of a single-life protocol: which lives run, in which order, on
// which shard, the hard-life file of a screen, and the result rows already in
// a run folder.
//
// A protocol is a list of lives (task, layout seed, masking), each run once
// per method. Lives come from a grid (tasks x trials x maskings) or from a
// hard-life file: the lives of the grid that the frozen prior fails within
// the life's budget (a screen). Lives are ordered round-robin over the tasks,
// so a protocol cut short has every task; a shard takes every n-th life, so
// every method of one life lands on one shard and the pairs a comparison
// needs complete together. Rows go to one file per shard, and a rerun, with
// any sharding, skips every life already in any of them.
#ifndef MTQ_SINGLE_LIFE_PROTOCOL_H_
#define MTQ_SINGLE_LIFE_PROTOCOL_H_

#include <cstdint>
#include <filesystem>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "single_life/life.h"
#include "storage/life_result.h"

namespace mtq::single_life {

struct LifeSpec {
  std::string task;
  uint64_t seed = 0;
  bool mask_goal = false;
};
bool operator==(const LifeSpec& a, const LifeSpec& b);

// The seed of trial `trial` of a run with config seed `run_seed`: every task,
// method and masking of one trial lives in the same layout seed.
uint64_t LifeSeed(uint64_t run_seed, uint64_t trial);

// tasks x trials x maskings, trial-major (trial 0 of every task, then 1, ...).
std::vector<LifeSpec> GridLives(const std::vector<std::string>& tasks, uint64_t trials,
                                uint64_t run_seed, const std::vector<bool>& maskings);

// "I/N" with 0 <= I < N; false for anything else.
bool ParseShard(const std::string& text, int* index, int* count);
// Lives index, index + count, ... of `lives`.
std::vector<LifeSpec> ShardOf(const std::vector<LifeSpec>& lives, int index, int count);
// The shard's rows file in RUN/results: lives.jsonl unsharded, else
// lives-I-of-N.jsonl.
std::string ResultFileName(int index, int count);

// Every row of RUN/results/lives*.jsonl by its key (storage::ResultKey): the
// first of a key wins, as in a merge. Cut rows are skipped.
std::map<std::string, std::string> ReadResultRows(const std::filesystem::path& results_dir);

// The setup rows are made at; rows of another setup in one run folder would
// mix two experiments, so a run refuses to add to them (CheckRowsMatch).
struct RowSetup {
  std::string prior;  // Prior::checksum
  uint64_t max_steps = 0;
  float reward_scale = 1;
  std::string precision = "fp32";  // nn::GemmPrecision; rows without one are fp32
};
// Throws std::runtime_error naming the file, the key and the field of the
// first row whose prior, max_steps, reward_scale or precision is not
// `setup`'s (a row without the first three is of an older format: another
// run folder, please).
void CheckRowsMatch(const std::map<std::string, std::string>& rows, const RowSetup& setup,
                    const std::filesystem::path& results_dir);

// A screen's outcome: which candidate lives the frozen prior failed.
struct HardLives {
  std::string prior;  // checksum of the prior screened
  std::string novelty;
  uint64_t max_steps = 0;
  std::map<std::string, int> screened, failed;  // per task
  std::vector<LifeSpec> lives;                  // the failed ones, round-robin over tasks
};
// From the frozen rows of `candidates`: every candidate must have its row
// (std::runtime_error naming the first missing one otherwise).
HardLives HardLivesFromRows(const std::vector<LifeSpec>& candidates,
                            const std::map<std::string, std::string>& rows,
                            const std::string& novelty, const RowSetup& setup);
// JSONL: a header line {"hard_lives": 1, prior, novelty, max_steps, screened,
// failed}, then {"task", "seed", "masking"} per life. Atomic.
void WriteHardLives(const std::string& path, const HardLives& h);
// Throws std::runtime_error with file:line for an unreadable file, a missing
// header or a malformed row.
HardLives ReadHardLives(const std::string& path);
// At most `per_task` lives of each task (all when <= 0), the order kept.
std::vector<LifeSpec> FirstPerTask(const std::vector<LifeSpec>& lives, int per_task);
// `lives` ordered round-robin over their tasks (in order of first
// appearance), each task's own order kept.
std::vector<LifeSpec> RoundRobin(const std::vector<LifeSpec>& lives);

// One run of a protocol's lives on one shard (mtq-single-life's work).
struct ProtocolRun {
  config::RunConfig config;  // single_life with every override applied
  std::vector<LifeSpec> lives;
  std::vector<storage::Method> methods;
  const Prior* prior = nullptr;
  std::string prior_dir, run_dir;
  int shard = 0, shards = 1;
  // The frozen prior over `lives`; the unsharded run that finds every
  // candidate's row writes the hard-life file `hard_lives`.
  bool screen = false;
  std::string hard_lives;
  // Write each pending life's distributed cluster config and print one JSON
  // line per life, run nothing (launch/mtq single-life --distributed).
  bool plan_distributed = false;
  int progress_every = 0;  // log a life's progress every N steps (0 = never)
};
// Runs (or plans) every pending life of the shard, each method in turn,
// appending its row; prints one line per life and a summary to `out`.
// Returns the exit code (130 when a stop was requested).
int RunProtocol(const ProtocolRun& run, std::ostream& out);

}  // namespace mtq::single_life

#endif  // MTQ_SINGLE_LIFE_PROTOCOL_H_
