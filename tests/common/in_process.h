// Driving a service in-process: its context from config text, and an
// in-memory BatchSource in place of the replay server.
#ifndef MTQ_TESTS_COMMON_IN_PROCESS_H_
#define MTQ_TESTS_COMMON_IN_PROCESS_H_

#include <unistd.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/batch_source.h"
#include "core/config.h"
#include "core/process.h"
#include "tests/common/subprocess.h"

namespace mtq::testing {

// A DDS domain of this test process's own, one per offset: UniqueDomain's,
// held by its lock, so that no other test process (of this run or another
// run at once, the cluster tests included) is on it. A pid-derived one met
// the cluster tests' domains and, one time in 40, another in-process test's.
inline uint32_t InProcessDomain(uint32_t offset = 0) {
  return static_cast<uint32_t>(UniqueDomain(1000 + static_cast<int>(offset)));
}

inline ProcessContext ContextFromText(const std::string& role, const std::string& config_text,
                                      const std::string& run_dir, uint32_t id = 0) {
  ProcessContext ctx;
  ctx.role = role;
  ctx.flags.run_dir = run_dir;
  ctx.flags.id = id;
  ctx.loaded = ParseRunConfig(config_text, role + ".pbtxt");
  return ctx;
}

// Batches made on demand by `make(table, demo_count)`; what was asked for
// is kept for the test to read.
class MemoryBatchSource : public BatchSource {
 public:
  using Maker = std::function<Batch(const std::string& table, uint32_t demo_count)>;
  struct Draw {
    std::string table;
    uint32_t demo_count = 0;
  };
  explicit MemoryBatchSource(Maker make) : make_(std::move(make)) {}

  void set_table(const std::string& table) override {
    std::lock_guard<std::mutex> lock(mu_);
    table_ = table;
  }
  void set_demo_count(uint32_t n) override {
    std::lock_guard<std::mutex> lock(mu_);
    demo_count_ = n;
  }
  bool Next(Batch* out, std::chrono::milliseconds) override {
    std::lock_guard<std::mutex> lock(mu_);
    *out = make_(table_, demo_count_);
    out->demo_count = static_cast<int>(std::min<uint32_t>(demo_count_, out->size));
    draws_.push_back({table_, demo_count_});
    return true;
  }
  uint64_t received() const override {
    std::lock_guard<std::mutex> lock(mu_);
    return draws_.size();
  }
  uint64_t waits() const override { return 0; }
  Json DropsJson() const override { return Json::object(); }
  std::vector<Draw> draws() const {
    std::lock_guard<std::mutex> lock(mu_);
    return draws_;
  }

 private:
  Maker make_;
  mutable std::mutex mu_;
  std::string table_;        // guarded by mu_
  uint32_t demo_count_ = 0;  // guarded by mu_
  std::vector<Draw> draws_;  // guarded by mu_
};

}  // namespace mtq::testing

#endif  // MTQ_TESTS_COMMON_IN_PROCESS_H_
