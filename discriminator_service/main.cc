// mtq-discriminator: the QWALE discriminator loop. See discriminator_service.h.
#include "discriminator_service/discriminator_service.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(argc, argv, "discriminator", "QWALE discriminator over DDS.",
                         [](mtq::ProcessContext& ctx) {
                           mtq::discriminator::DiscriminatorService service(ctx);
                           return service.Run();
                         });
}
