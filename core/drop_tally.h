// Counts of dropped input by kind, for every service's status: what was
// malformed, stale, foreign or a duplicate, and how often.
#ifndef MTQ_CORE_DROP_TALLY_H_
#define MTQ_CORE_DROP_TALLY_H_

#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "core/json.h"
#include "core/logging.h"

namespace mtq {

// Dropped samples by kind, logged at most once a second per counter set.
// `kinds` are listed (at 0) in Snapshot and ToJson before any is dropped, so
// that status readers find every counter; `expected` kinds (a resend's
// duplicates, say) are logged at info, the others as warnings.
class DropTally {
 public:
  explicit DropTally(std::string what, const std::vector<std::string>& kinds = {},
                     std::set<std::string> expected = {});
  void Drop(const std::string& kind, const std::string& detail, uint64_t n = 1);
  std::map<std::string, uint64_t> Snapshot() const;
  uint64_t Count(const std::string& kind) const;
  uint64_t Total() const;
  Json ToJson() const;  // {"kind": count, ...}

 private:
  std::string what_;
  std::set<std::string> expected_;
  mutable std::mutex mu_;
  std::map<std::string, uint64_t> counts_;  // guarded by mu_
  RateLimitedLog log_;
};

}  // namespace mtq

#endif  // MTQ_CORE_DROP_TALLY_H_
