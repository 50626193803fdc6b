// A library that includes a service with angle brackets: check_layers must
// reject it; the system, third-party and lower-layer headers beside it pass.
#include <vector>
#include <Eigen/Core>
#include <core/config.h>
#include <tasks/task.h>
#include <replay_server/replay_store.h>
