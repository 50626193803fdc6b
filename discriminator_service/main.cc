// mtq-discriminator: the QWALE discriminator loop. See discriminator_service.h.
#include "core/dds_security.h"
#include "discriminator_service/discriminator_service.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(
      argc, argv, "discriminator", "QWALE discriminator over DDS.", [](mtq::ProcessContext& ctx) {
        mtq::dds::CheckSecurity(ctx.config().dds());  // before the service touches its files
        mtq::discriminator::DiscriminatorService service(ctx);
        return service.Run();
      });
}
