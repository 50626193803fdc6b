// mtq-learner: the MT-SAC learner. See learner/learner_service.h.
#include "core/dds_security.h"
#include "learner/learner_service.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(
      argc, argv, "learner", "MT-SAC learner over DDS.", [](mtq::ProcessContext& ctx) {
        mtq::dds::CheckSecurity(ctx.config().dds());  // before the service touches its files
        mtq::learner::LearnerService service(ctx);
        return service.Run();
      });
}
