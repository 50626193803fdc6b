#include "replay_server/request_check.h"

#include "core/wire_codec.h"
#include "replay_server/replay_store.h"

namespace mtq::replay {

const char* SampleRequestFault(const wire::SampleRequest& r, int num_tasks, std::string* detail) {
  if (r.batch_size() == 0 || r.batch_size() > kMaxWireBatch) {
    *detail = "batch_size " + std::to_string(r.batch_size());
    return "absurd_length";
  }
  if (!ParseTableKind(r.table())) {
    *detail = r.table();
    return "unknown_table";
  }
  if (r.task() < -1 || r.task() >= num_tasks) {
    *detail = std::to_string(r.task());
    return "unknown_task";
  }
  if (r.demo_count() > r.batch_size()) {
    *detail = std::to_string(r.demo_count()) + " of a batch of " + std::to_string(r.batch_size());
    return "bad_demo_count";
  }
  return nullptr;
}

}  // namespace mtq::replay
