// A library header that includes a service: check_layers must reject it.
#include "replay_server/replay_store.h"
#include "core/batch.h"
