// The common frame of every mtqwale process: flags, config, logging, signals.
//
//   int main(int argc, char** argv) {
//     return mtq::RunProcess(argc, argv, "learner", "MT-SAC learner",
//                            [](mtq::ProcessContext& ctx) { return RunLearner(ctx); });
//   }
//
// A bad flag or config prints "file:line:col: field: message" to stderr and
// exits with code 2 before anything is started.
#ifndef MTQ_CORE_PROCESS_H_
#define MTQ_CORE_PROCESS_H_

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "core/cli.h"
#include "core/config.h"

namespace mtq {

struct ProcessContext {
  std::string role;
  CommonFlags flags;
  LoadedConfig loaded;
  std::vector<std::string> positional;  // the arguments that are not flags, in order
  const config::RunConfig& config() const { return loaded.config(); }
  const std::string& run_dir() const { return flags.run_dir; }
  uint32_t id() const { return flags.id; }
};

// Set by SIGINT/SIGTERM; services poll it to stop cleanly.
bool StopRequested();
void RequestStop();
// Sleeps up to `ms`, returning early (true) when a stop was requested.
bool SleepOrStop(int ms);

using ProcessBody = std::function<int(ProcessContext&)>;
using ExtraFlags = std::function<void(FlagParser*)>;

// config_required = false: a tool that can run without --config (ctx.config()
// is then the defaults and ctx.loaded.file() is empty).
int RunProcess(int argc, char** argv, const std::string& role, const std::string& description,
               const ProcessBody& body, const ExtraFlags& extra_flags = nullptr,
               bool config_required = true);

}  // namespace mtq

#endif  // MTQ_CORE_PROCESS_H_
