#include "core/process.h"

#include <chrono>
#include <csignal>
#include <exception>
#include <filesystem>
#include <iostream>
#include <thread>

#include <spdlog/spdlog.h>

#include "core/logging.h"

namespace mtq {
namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop.store(true); }

}  // namespace

bool StopRequested() { return g_stop.load(); }
void RequestStop() { g_stop.store(true); }

bool SleepOrStop(int ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < until) {
    if (g_stop.load()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(std::min(ms, 20)));
  }
  return g_stop.load();
}

int RunProcess(int argc, char** argv, const std::string& role, const std::string& description,
               const ProcessBody& body, const ExtraFlags& extra_flags, bool config_required) {
  ProcessContext ctx;
  ctx.role = role;
  try {
    FlagParser parser("mtq-" + role, description);
    ctx.flags.Register(&parser);
    if (extra_flags) extra_flags(&parser);
    if (!parser.Parse(argc, argv)) return 0;
    ctx.positional = parser.positional();
    if (ctx.flags.config.empty() && config_required) throw FlagError("--config is required");
    if (!ctx.flags.config.empty()) ctx.loaded = LoadRunConfig(ctx.flags.config);
    if (ctx.flags.participant_id < -1 || ctx.flags.participant_id > 119) {
      throw FlagError("--participant-id " + std::to_string(ctx.flags.participant_id) +
                      " is outside -1..119");
    }
    if (ctx.flags.participant_id >= 0) {
      ctx.loaded.mutable_config()->mutable_dds()->set_participant_id(
          static_cast<int32_t>(ctx.flags.participant_id));
    }
    // A process of the cluster authenticates as itself (tools that only watch
    // override it with dds::WatcherDds).
    auto* security = ctx.loaded.mutable_config()->mutable_dds()->mutable_security();
    if (security->identity().empty()) {
      security->set_identity(role + "-" + std::to_string(ctx.flags.id));
    }
    std::filesystem::create_directories(ctx.flags.run_dir);
    InitLogging(role, ctx.flags.id, ctx.flags.run_dir, ctx.flags.log_level);
  } catch (const std::exception& e) {
    std::cerr << "mtq-" << role << ": " << e.what() << "\n";
    return 2;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    const auto& security = ctx.config().dds().security();
    spdlog::info("starting (config {}, run dir {}, DDS Security {})", ctx.flags.config,
                 ctx.flags.run_dir,
                 security.enabled() ? "on, identity " + security.identity() : std::string("off"));
    const int rc = body(ctx);
    spdlog::info("stopped (exit code {})", rc);
    spdlog::default_logger()->flush();
    return rc;
  } catch (const ConfigError& e) {
    spdlog::critical("config error: {}", e.what());
    return 2;
  } catch (const FlagError& e) {
    spdlog::critical("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::critical("fatal: {}", e.what());
    spdlog::default_logger()->flush();
    return 1;
  }
}

}  // namespace mtq
