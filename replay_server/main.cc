// mtq-replay: replay and prior-data server. See replay_server/replay_service.h.
#include "core/dds_security.h"
#include "replay_server/replay_service.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(
      argc, argv, "replay", "Replay tables, WAL and prior data over DDS.",
      [](mtq::ProcessContext& ctx) {
        mtq::dds::CheckSecurity(ctx.config().dds());  // before the service touches its files
        mtq::replay::ReplayService service(ctx);
        return service.Run();
      });
}
