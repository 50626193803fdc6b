// Conversions between wire samples (idl/mtq_wire.idl) and in-process types,
// with the validation every receiver applies before trusting a sample.
#ifndef MTQ_CORE_WIRE_CODEC_H_
#define MTQ_CORE_WIRE_CODEC_H_

#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "core/batch.h"
#include "core/drop_tally.h"
#include "core/json.h"
#include "core/logging.h"
#include "idl/mtq_wire.h"
#include "idl/nn.pb.h"

namespace mtq {

inline constexpr uint32_t kMaxWireBatch = 10000;       // transitions per sample
inline constexpr size_t kMaxWeightsBytes = 64u << 20;  // serialised NetParams

// Batch -> wire. prior_q is not part of TransitionBatch (see SampleReply).
void BatchToWire(const Batch& b, uint64_t first_transition_seq, wire::TransitionBatch* w);
// wire -> Batch. Returns false with a drop kind ("wrong_dims", "absurd_length")
// and a detail when the sample's sizes disagree. Values are checked later (NaN, task).
bool BatchFromWire(const wire::TransitionBatch& w, Batch* out, std::string* kind,
                   std::string* detail);
// The later value check of a decoded batch, for consumers that trust a sample
// no more than its sender: false with kind "non_finite" or "implausible_value"
// (TransitionValueFault, core/batch.h, of a value in obs, action, reward, next_obs or
// prior_q) or "unknown_task" (a task outside [0, num_tasks); num_tasks 0 =
// unchecked) and a detail.
bool BatchValuesValid(const Batch& b, int num_tasks, std::string* kind, std::string* detail);

void PackWeights(const nn::NetParams& params, const std::string& kind, uint64_t version,
                 wire::Weights* w);
// Returns false with a kind ("bad_crc", "absurd_length", "unparsable") on failure.
bool UnpackWeights(const wire::Weights& w, nn::NetParams* params, std::string* kind);

// The one run filter: true when a sample's header is of `run_id`; a sample of
// another run (a second cluster on the domain, a stranger) is counted in
// `drops` as foreign_run, logged at most once a second, and to be dropped.
bool OfRun(const wire::MsgHeader& h, const std::string& run_id, DropTally* drops);

}  // namespace mtq

namespace mtq {
// True when a control sample is meant for (role, id): target "*", "role" or "role:id".
bool ControlTargets(const wire::Control& c, const std::string& role, uint32_t id);
// A per-writer sequence base that keeps growing across restarts of the process
// (microseconds since the epoch at start), so receivers' high-water marks hold.
uint64_t RestartSafeSeqBase();
}  // namespace mtq
#endif  // MTQ_CORE_WIRE_CODEC_H_
