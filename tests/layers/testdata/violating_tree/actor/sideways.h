// A service header that includes another service: check_layers must reject it.
#include "learner/learner_service.h"
