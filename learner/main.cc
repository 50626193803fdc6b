// mtq-learner: the MT-SAC learner. See learner/learner_service.h.
#include "learner/learner_service.h"

int main(int argc, char** argv) {
  return mtq::RunProcess(argc, argv, "learner", "MT-SAC learner over DDS.",
                         [](mtq::ProcessContext& ctx) {
                           mtq::learner::LearnerService service(ctx);
                           return service.Run();
                         });
}
