#include "acting/acting_inputs.h"

#include <spdlog/spdlog.h>

#include "core/wire_codec.h"

namespace mtq::acting {

ActingInputs::ActingInputs(dds::Participant& participant, const dds::Identity& who) : who_(who) {
  const dds::WriterIdentity* identities = &participant.identities();
  policy_reader_ = std::make_unique<dds::Reader<wire::WeightsPubSubType>>(
      participant, dds::kPolicyTopic, "policy_reader",
      [this, identities](wire::Weights& w, const dds::fdds::SampleInfo& info) {
        if (!OfRun(w.header(), who_.run_id, &drops_)) return;
        if (!dds::FromItsIdentity(*identities, w.header(), info, &drops_)) return;
        if (w.kind() != "actor") {
          drops_.Drop("wrong_kind", w.kind());
          return;
        }
        const uint64_t before = policy_.version();
        if (policy_.Offer(w, &drops_) && before == 0) {
          spdlog::info("first policy received: version {}", w.version());
        }
      });
  control_reader_ = std::make_unique<dds::Reader<wire::ControlPubSubType>>(
      participant, dds::kControlTopic, "control_reader",
      [this, identities](wire::Control& c, const dds::fdds::SampleInfo& info) {
        if (!OfRun(c.header(), who_.run_id, &drops_)) return;
        if (!dds::FromItsIdentity(*identities, c.header(), info, &drops_)) return;
        if (!ControlTargets(c, who_.role, who_.id)) return;
        if (c.command() == "stop") {
          stop_ = true;
        } else {
          drops_.Drop("unknown_command", c.command());
        }
      });
}

}  // namespace mtq::acting
