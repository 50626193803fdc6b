// Where a service's training batches come from: the replay server over DDS in
// a cluster (dds::SampleClient), or batches made in memory when a test drives
// the learner or the discriminator in-process.
#ifndef MTQ_CORE_BATCH_SOURCE_H_
#define MTQ_CORE_BATCH_SOURCE_H_

#include <chrono>
#include <cstdint>
#include <string>

#include "core/batch.h"
#include "core/json.h"

namespace mtq {

class BatchSource {
 public:
  virtual ~BatchSource() = default;
  // What batches asked for from now on draw: the table ("online", "prior",
  // "mixed", "uniform", "demo"), and how many rows of each come first from
  // the demo table (clamped to the batch size).
  virtual void set_table(const std::string& table) = 0;
  virtual void set_demo_count(uint32_t n) = 0;
  // Waits up to `timeout` for the next batch; false on timeout.
  virtual bool Next(Batch* out, std::chrono::milliseconds timeout) = 0;
  virtual uint64_t received() const = 0;  // batches handed out
  virtual uint64_t waits() const = 0;     // Next() calls that found no batch ready
  virtual Json DropsJson() const = 0;     // dropped replies by kind, for the status
};

}  // namespace mtq

#endif  // MTQ_CORE_BATCH_SOURCE_H_
