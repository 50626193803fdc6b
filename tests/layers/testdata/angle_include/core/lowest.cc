// The lowest library reaches up to a service and to tests/ with angle brackets:
// both rejected.
#include <google/protobuf/message.h>
#include <idl/config.pb.h>
#include <single_life/life.h>
#include <tests/common/cluster.h>
