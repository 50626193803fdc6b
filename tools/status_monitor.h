// Collects the latest Status of every process of a run from mtq/status.
#ifndef MTQ_TOOLS_STATUS_MONITOR_H_
#define MTQ_TOOLS_STATUS_MONITOR_H_

#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/dds.h"

namespace mtq::tools {

struct ProcessStatus {
  std::string role;
  uint32_t id = 0;
  std::string state, host;
  int32_t pid = 0;
  uint64_t seq = 0;
  uint64_t stamp_ns = 0;
  std::string counters_json;
  uint64_t received_ns = 0;  // this host's clock when it came (age: no cross-host skew)
};

class StatusMonitor {
 public:
  StatusMonitor(dds::Participant& p, std::string run_id);
  std::vector<ProcessStatus> Snapshot() const;
  size_t size() const;
  uint64_t foreign_dropped() const;
  // Statuses dropped because counters_json is not a JSON object, or the role
  // or sizes are absurd (they would break `mtq status --json` for everyone).
  uint64_t malformed_dropped() const;
  // Statuses whose role and id are not those of the certificate that wrote
  // them (dds.security on; dds_identity.h): a forged row of another process.
  uint64_t impersonated_dropped() const;

 private:
  std::string run_id_;
  mutable std::mutex mu_;
  std::map<std::pair<std::string, uint32_t>, ProcessStatus> latest_;  // guarded by mu_
  uint64_t foreign_ = 0;                                              // guarded by mu_
  uint64_t malformed_ = 0;                                            // guarded by mu_
  uint64_t impersonated_ = 0;                                         // guarded by mu_
  dds::Reader<wire::StatusPubSubType> reader_;
};

// True when `s` is one JSON object (strict syntax, bounded nesting).
bool IsJsonObject(const std::string& s);
// True when a status row may be listed: a role, sizes within bounds, and
// counters that are one JSON object (else they break `mtq status --json`).
bool WellFormedStatus(const wire::Status& s);

// One JSON array of all statuses (for `launch/mtq status --json`).
std::string StatusesToJson(const std::vector<ProcessStatus>& statuses);
// A human table.
std::string StatusesToTable(const std::vector<ProcessStatus>& statuses);

}  // namespace mtq::tools

#endif  // MTQ_TOOLS_STATUS_MONITOR_H_
