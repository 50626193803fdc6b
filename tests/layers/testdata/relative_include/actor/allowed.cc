// Relative includes the rule allows: a library (../core/...), this folder's own
// (detail/...), and a relative path that stays in actor/ (../actor/...).
#include "../core/config.h"
#include "detail/helper.h"
#include "../actor/relative.h"
#include "./detail/helper.h"
