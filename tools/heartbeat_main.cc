// mtq-heartbeat: publishes this process's Status on mtq/status until stopped
// (or --beats N). The smallest real DDS participant of the cluster; used by
// the tests and to check that hosts see each other.
#include <spdlog/spdlog.h>

#include "core/dds.h"
#include "core/json.h"
#include "core/process.h"

int main(int argc, char** argv) {
  int64_t beats = 0;
  int64_t period_ms = 200;
  return mtq::RunProcess(
      argc, argv, "heartbeat", "Publishes Status samples on mtq/status.",
      [&](mtq::ProcessContext& ctx) {
        mtq::dds::Participant participant(ctx.config().dds());
        std::atomic<int64_t> sent{0};
        mtq::dds::StatusReporter status(
            participant, {ctx.config().run_id(), "heartbeat", ctx.id()},
            [&] {
              return mtq::JsonText(mtq::Json{{"beats", sent.load()}});
            },
            std::chrono::milliseconds(period_ms));
        status.SetState("running");
        while (!mtq::SleepOrStop(static_cast<int>(period_ms))) {
          ++sent;
          if (beats > 0 && sent.load() >= beats) break;
        }
        status.SetState("stopped");
        return 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddInt("beats", &beats, "stop after N beats (0 = until SIGINT/SIGTERM)");
        flags->AddInt("period-ms", &period_ms, "beat period");
      });
}
