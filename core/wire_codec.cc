#include "core/wire_codec.h"

#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

#include "core/crc32.h"
#include "core/json.h"

namespace mtq {

void BatchToWire(const Batch& b, uint64_t first_transition_seq, wire::TransitionBatch* w) {
  w->first_transition_seq(first_transition_seq);
  w->count(static_cast<uint32_t>(b.size));
  w->obs_dim(kObsDim);
  w->act_dim(kActDim);
  w->task().assign(b.task.begin(), b.task.begin() + b.size);
  w->obs().assign(b.obs.begin(), b.obs.begin() + static_cast<size_t>(b.size) * kObsDim);
  w->action().assign(b.action.begin(), b.action.begin() + static_cast<size_t>(b.size) * kActDim);
  w->reward().assign(b.reward.begin(), b.reward.begin() + b.size);
  w->next_obs().assign(b.next_obs.begin(),
                       b.next_obs.begin() + static_cast<size_t>(b.size) * kObsDim);
  w->terminal().assign(b.terminal.begin(), b.terminal.begin() + b.size);
}

bool BatchFromWire(const wire::TransitionBatch& w, Batch* out, std::string* kind,
                   std::string* detail) {
  const size_t n = w.count();
  if (n == 0 || n > kMaxWireBatch) {
    *kind = "absurd_length";
    *detail = "count " + std::to_string(n);
    return false;
  }
  if (w.obs_dim() != static_cast<uint32_t>(kObsDim) ||
      w.act_dim() != static_cast<uint32_t>(kActDim) || w.task().size() != n ||
      w.obs().size() != n * kObsDim || w.action().size() != n * kActDim || w.reward().size() != n ||
      w.next_obs().size() != n * kObsDim || w.terminal().size() != n) {
    *kind = "wrong_dims";
    *detail = "count " + std::to_string(n) + " obs_dim " + std::to_string(w.obs_dim()) +
              " act_dim " + std::to_string(w.act_dim()) + " obs " + std::to_string(w.obs().size());
    return false;
  }
  out->Resize(static_cast<int>(n));
  std::copy(w.task().begin(), w.task().end(), out->task.begin());
  std::copy(w.obs().begin(), w.obs().end(), out->obs.begin());
  std::copy(w.action().begin(), w.action().end(), out->action.begin());
  std::copy(w.reward().begin(), w.reward().end(), out->reward.begin());
  std::copy(w.next_obs().begin(), w.next_obs().end(), out->next_obs.begin());
  std::copy(w.terminal().begin(), w.terminal().end(), out->terminal.begin());
  out->prior_q.clear();
  return true;
}

bool BatchValuesValid(const Batch& b, int num_tasks, std::string* kind, std::string* detail) {
  for (const auto* v : {&b.obs, &b.action, &b.reward, &b.next_obs, &b.prior_q}) {
    for (float x : *v) {
      if (const char* fault = TransitionValueFault(x)) {
        *kind = fault;
        *detail = std::to_string(x);
        return false;
      }
    }
  }
  for (int32_t t : b.task) {
    if (t < 0 || (num_tasks > 0 && t >= num_tasks)) {
      *kind = "unknown_task";
      *detail = std::to_string(t);
      return false;
    }
  }
  return true;
}

void PackWeights(const nn::NetParams& params, const std::string& kind, uint64_t version,
                 wire::Weights* w) {
  const std::string bytes = params.SerializeAsString();
  w->kind(kind);
  w->version(version);
  w->payload().assign(bytes.begin(), bytes.end());
  w->crc32(Crc32(bytes));
}

bool UnpackWeights(const wire::Weights& w, nn::NetParams* params, std::string* kind) {
  if (w.payload().empty() || w.payload().size() > kMaxWeightsBytes) {
    *kind = "absurd_length";
    return false;
  }
  if (Crc32(w.payload().data(), w.payload().size()) != w.crc32()) {
    *kind = "bad_crc";
    return false;
  }
  if (!params->ParseFromArray(w.payload().data(), static_cast<int>(w.payload().size()))) {
    *kind = "unparsable";
    return false;
  }
  return true;
}

bool OfRun(const wire::MsgHeader& h, const std::string& run_id, DropTally* drops) {
  if (h.run_id() == run_id) return true;
  drops->Drop("foreign_run", h.run_id());
  return false;
}

}  // namespace mtq

namespace mtq {

bool ControlTargets(const wire::Control& c, const std::string& role, uint32_t id) {
  return c.target() == "*" || c.target() == role || c.target() == role + ":" + std::to_string(id);
}

uint64_t RestartSafeSeqBase() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace mtq
