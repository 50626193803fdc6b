// What an acting process reads from the cluster: the newest actor policy on
// mtq/policy (kept in a PolicySlot) and stop commands on mtq/control meant
// for it; foreign, stale and malformed samples are counted and dropped.
#ifndef MTQ_ACTING_ACTING_INPUTS_H_
#define MTQ_ACTING_ACTING_INPUTS_H_

#include <atomic>
#include <memory>

#include "acting/policy_slot.h"
#include "core/dds.h"
#include "core/drop_tally.h"
#include "core/json.h"

namespace mtq::acting {

class ActingInputs {
 public:
  // who: the acting process (its run id filters, its role and id address
  // the control commands).
  ActingInputs(dds::Participant& participant, const dds::Identity& who);
  const PolicySlot& policy() const { return policy_; }
  bool stop_requested() const { return stop_.load(); }  // a "stop" control arrived
  Json DropsJson() const { return drops_.ToJson(); }

 private:
  dds::Identity who_;
  PolicySlot policy_;
  DropTally drops_{"weights/control"};
  std::atomic<bool> stop_{false};
  // Last: destroyed first, so no callback outlives the slot.
  std::unique_ptr<dds::Reader<wire::WeightsPubSubType>> policy_reader_;
  std::unique_ptr<dds::Reader<wire::ControlPubSubType>> control_reader_;
};

}  // namespace mtq::acting

#endif  // MTQ_ACTING_ACTING_INPUTS_H_
