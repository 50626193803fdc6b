// mtq-life-actor: the acting process of a distributed single life.
#include "core/dds_security.h"
#include "core/process.h"
#include "single_life/life_actor.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(
      argc, argv, "actor", "One single life's acting process.", [](mtq::ProcessContext& ctx) {
        mtq::dds::CheckSecurity(ctx.config().dds());  // before the service touches its files
        mtq::single_life::LifeActorService service(ctx);
        return service.Run();
      });
}
