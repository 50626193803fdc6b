// A service that reaches another service with a relative path: check_layers
// resolves it against this file's folder (learner/learner_service.h) and must
// reject it.
#include "../learner/learner_service.h"
