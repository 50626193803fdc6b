// mtq-status: listens on mtq/status and prints every process of the run.
//   mtq-status --config run.pbtxt [--json] [--wait-ms 1500] [--expect N]
//   mtq-status --config run.pbtxt --follow [--interval-ms 1000]
//   mtq-status ... --identity probe    (DDS Security: status only; the pods' probes)
// With --expect N it waits (up to --wait-ms) until N processes have reported
// and exits 1 if they did not. --follow prints one JSON array line of every
// process (age_s: seconds since its last status reached us) per interval
// until stopped: the feed of `launch/mtq monitor`.
#include <iostream>
#include <thread>

#include "core/process.h"
#include "tools/status_monitor.h"

int main(int argc, char** argv) {
  bool json = false;
  int64_t wait_ms = 1500;
  int64_t expect = 0;
  bool follow = false;
  int64_t interval_ms = 1000;
  std::string require_state, identity = mtq::dds::kMonitorIdentity;
  return mtq::RunProcess(
      argc, argv, "status", "Prints the latest status of every process of the run.",
      [&](mtq::ProcessContext& ctx) {
        if (identity != mtq::dds::kMonitorIdentity && identity != mtq::dds::kProbeIdentity) {
          throw mtq::FlagError("--identity: monitor or probe, not '" + identity + "'");
        }
        mtq::config::DdsConfig dds = mtq::dds::WatcherDds(ctx.config().dds());
        dds.mutable_security()->set_identity(identity);
        mtq::dds::Participant participant(dds);
        mtq::tools::StatusMonitor monitor(participant, ctx.config().run_id());
        if (follow) {
          if (interval_ms < 10) throw mtq::FlagError("--interval-ms: at least 10");
          do {
            std::cout << mtq::tools::StatusesToJson(monitor.Snapshot()) << std::endl;
            if (!std::cout) return 0;  // the reader went away
          } while (!mtq::SleepOrStop(static_cast<int>(interval_ms)));
          return 0;
        }
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
        auto enough = [&] {
          if (expect <= 0) return false;
          const auto snap = monitor.Snapshot();
          int64_t n = 0;
          for (const auto& s : snap) n += require_state.empty() || s.state == require_state;
          return n >= expect;
        };
        while (std::chrono::steady_clock::now() < deadline && !enough() && !mtq::StopRequested()) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        const auto snap = monitor.Snapshot();
        std::cout << (json ? mtq::tools::StatusesToJson(snap) + "\n"
                           : mtq::tools::StatusesToTable(snap));
        return (expect > 0 && !enough()) ? 1 : 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddBool("json", &json, "print JSON");
        flags->AddInt("wait-ms", &wait_ms, "how long to listen");
        flags->AddInt("expect", &expect, "wait until N processes reported; exit 1 if not");
        flags->AddBool("follow", &follow, "print every process as one JSON line per interval");
        flags->AddInt("interval-ms", &interval_ms, "with --follow: the interval");
        flags->AddString("state", &require_state,
                         "with --expect: count only processes in this state");
        flags->AddString("identity", &identity,
                         "with DDS Security: monitor (every topic) or probe (mtq/status only)");
      });
}
