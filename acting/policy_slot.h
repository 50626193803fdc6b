// The newest policy received on mtq/policy, for an acting loop (the training
// actor's, a single life's).
#ifndef MTQ_ACTING_POLICY_SLOT_H_
#define MTQ_ACTING_POLICY_SLOT_H_

#include <cstdint>
#include <memory>
#include <mutex>

#include "core/drop_tally.h"
#include "idl/mtq_wire.h"
#include "rl/sac.h"

namespace mtq::acting {

// Holds the newest policy; readers act with whatever is current (and keep the
// last one when the learner goes away).
class PolicySlot {
 public:
  // Returns false (and counts the drop) for stale, implausible (a version
  // above kMaxPlausibleVersion), non-finite or otherwise invalid weights.
  bool Offer(const wire::Weights& w, DropTally* drops);
  // 2^40: a learner publishing 1,000 versions a second takes 35 years.
  static constexpr uint64_t kMaxPlausibleVersion = uint64_t{1} << 40;
  std::shared_ptr<rl::Policy> Get(uint64_t* version) const;
  uint64_t version() const;

 private:
  mutable std::mutex mu_;
  std::shared_ptr<rl::Policy> policy_;  // guarded by mu_
  uint64_t version_ = 0;                // guarded by mu_
};

}  // namespace mtq::acting

#endif  // MTQ_ACTING_POLICY_SLOT_H_
