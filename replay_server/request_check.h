// The replay server's check of a SampleRequest from the network, before it
// is queued: a request the store cannot serve would stay at its queue's head.
#ifndef MTQ_REPLAY_SERVER_REQUEST_CHECK_H_
#define MTQ_REPLAY_SERVER_REQUEST_CHECK_H_

#include <string>

#include "idl/mtq_wire.h"

namespace mtq::replay {

// nullptr when the request may be served; else its drop kind ("absurd_length":
// batch_size 0 or above kMaxWireBatch, "unknown_table", "unknown_task": outside
// [-1, num_tasks), "bad_demo_count": above batch_size) with *detail set.
const char* SampleRequestFault(const wire::SampleRequest& r, int num_tasks, std::string* detail);

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_REQUEST_CHECK_H_
