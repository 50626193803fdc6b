// mtq-actor: MuJoCo task actors. See actor/actor_service.h.
#include "actor/actor_service.h"
#include "core/dds_security.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(
      argc, argv, "actor", "Runs task environments and publishes transitions.",
      [](mtq::ProcessContext& ctx) {
        mtq::dds::CheckSecurity(ctx.config().dds());  // before the service touches its files
        mtq::actor::ActorService service(ctx);
        return service.Run();
      });
}
