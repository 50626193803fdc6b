// spdlog setup: every line carries the process role and id, to the console
// (stderr) and to <run_dir>/logs/<role>-<id>.log.
#ifndef MTQ_CORE_LOGGING_H_
#define MTQ_CORE_LOGGING_H_

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace mtq {

// Throws std::invalid_argument for an unknown level name.
void InitLogging(const std::string& role, uint32_t id, const std::string& run_dir,
                 const std::string& level);

// The pattern used for every line; exposed for tests.
std::string LogPattern(const std::string& role, uint32_t id);

// Lets one log line through per interval per key: for per-sample warnings
// (malformed DDS samples) that must not flood the log.
class RateLimitedLog {
 public:
  explicit RateLimitedLog(std::chrono::milliseconds interval = std::chrono::seconds(1))
      : interval_(interval) {}
  // True when a line may be written now; `suppressed` gets how many were
  // swallowed since the last line.
  bool Allow(uint64_t* suppressed);

 private:
  std::mutex mu_;
  std::chrono::milliseconds interval_;
  std::chrono::steady_clock::time_point last_{};
  uint64_t suppressed_ = 0;  // guarded by mu_
};

}  // namespace mtq

#endif  // MTQ_CORE_LOGGING_H_
