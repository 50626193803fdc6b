// mtq-control: publishes one command on mtq/control, e.g.
//   mtq-control --config run.pbtxt --target replay --command export_prior --args data/prior.mtqd
// Waits until --readers control readers are matched (discovery), then sends.
#include <iostream>

#include "core/dds.h"
#include "core/process.h"
#include "core/wire_codec.h"

int main(int argc, char** argv) {
  std::string target = "*", command, args;
  int64_t wait_ms = 5000;
  int64_t readers = 1;
  return mtq::RunProcess(
      argc, argv, "control", "Sends a command to the processes of a run.",
      [&](mtq::ProcessContext& ctx) {
        if (command.empty()) throw mtq::FlagError("--command is required");
        mtq::config::DdsConfig dds = ctx.config().dds();
        dds.mutable_security()->set_identity(mtq::dds::kOperatorIdentity);
        mtq::dds::Participant participant(dds);
        mtq::dds::Writer<mtq::wire::ControlPubSubType> writer(participant, mtq::dds::kControlTopic,
                                                              "control_writer");
        // VOLATILE: a reader that is not matched yet would miss the command,
        // so wait until every expected listener is there.
        if (!writer.WaitForMatch(static_cast<int>(readers), std::chrono::milliseconds(wait_ms))) {
          std::cerr << "mtq-control: only " << writer.matched() << " of " << readers
                    << " listeners matched on " << mtq::dds::kControlTopic << "\n";
          return 1;
        }
        mtq::wire::Control c;
        mtq::dds::FillHeader({ctx.config().run_id(), "control", ctx.id()},
                             mtq::RestartSafeSeqBase(), 0, &c.header());
        c.command(command);
        c.target(target);
        c.args(args);
        writer.Write(c);
        writer.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
        return 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddString("target", &target, "role, role:id or *");
        flags->AddString("command", &command, "stop | export_prior | flush");
        flags->AddString("args", &args, "command argument");
        flags->AddInt("wait-ms", &wait_ms, "how long to wait for the listeners");
        flags->AddInt("readers", &readers, "wait until this many control readers are matched");
      });
}
