#include "acting/policy_slot.h"

#include <string>

#include "core/nn/serialize.h"
#include "core/wire_codec.h"

namespace mtq::acting {

bool PolicySlot::Offer(const wire::Weights& w, DropTally* drops) {
  // A version near 2^64 would make every real later one look stale.
  if (w.version() > kMaxPlausibleVersion) {
    drops->Drop("implausible_version", std::to_string(w.version()));
    return false;
  }
  nn::NetParams params;
  std::string kind;
  if (!UnpackWeights(w, &params, &kind)) {
    drops->Drop(kind, "policy version " + std::to_string(w.version()));
    return false;
  }
  if (!nn::AllFinite(params)) {  // acting on them would put NaN actions into the world
    drops->Drop("non_finite", "policy version " + std::to_string(w.version()));
    return false;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (w.version() <= version_) {
      drops->Drop("stale_version", std::to_string(w.version()) + " <= " + std::to_string(version_));
      return false;
    }
  }
  std::shared_ptr<rl::Policy> policy;
  try {
    policy = std::make_shared<rl::Policy>(rl::Policy::FromParams(params));
  } catch (const std::exception& e) {
    drops->Drop("bad_params", e.what());
    return false;
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (w.version() <= version_) return false;
  policy_ = std::move(policy);
  version_ = w.version();
  return true;
}

std::shared_ptr<rl::Policy> PolicySlot::Get(uint64_t* version) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (version != nullptr) *version = version_;
  return policy_;
}

uint64_t PolicySlot::version() const {
  std::lock_guard<std::mutex> lock(mu_);
  return version_;
}

}  // namespace mtq::acting
