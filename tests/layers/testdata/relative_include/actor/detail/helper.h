// Included as "detail/helper.h" from actor/allowed.cc: actor/'s own.
#include "../../core/config.h"
