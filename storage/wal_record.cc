#include "storage/wal_record.h"

#include <cstring>

namespace mtq::storage {
namespace {

static_assert(sizeof(float) == 4, "f32");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "replay on-disk formats assume a little-endian host"
#endif

constexpr size_t kTransitionBytes = 1 + 4 + 8 + 4 + 1 + 1 + 4 + 4 + 4 * (2 * kObsDim + kActDim);

template <typename T>
void Put(std::string* s, const T& v) {
  s->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
T Get(const char*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

}  // namespace

TransitionView WalTransition::View() const {
  TransitionView t;
  t.obs = obs.data();
  t.action = action.data();
  t.reward = reward;
  t.next_obs = next_obs.data();
  t.terminal = terminal;
  t.task = task;
  t.prior_q = prior_q;
  return t;
}

void EncodeTransitionTo(uint32_t actor, uint64_t seq, const TransitionView& t, bool has_prior_q,
                        std::string* out) {
  std::string& s = *out;
  s.clear();
  s.reserve(kTransitionBytes);
  Put<uint8_t>(&s, static_cast<uint8_t>(WalRecordType::kTransition));
  Put(&s, actor);
  Put(&s, seq);
  Put(&s, t.task);
  Put(&s, t.terminal);
  Put<uint8_t>(&s, has_prior_q ? 1 : 0);
  Put(&s, t.reward);
  Put(&s, t.prior_q);
  s.append(reinterpret_cast<const char*>(t.obs), 4 * kObsDim);
  s.append(reinterpret_cast<const char*>(t.action), 4 * kActDim);
  s.append(reinterpret_cast<const char*>(t.next_obs), 4 * kObsDim);
}

std::string EncodeTransition(uint32_t actor, uint64_t seq, const TransitionView& t,
                             bool has_prior_q) {
  std::string s;
  EncodeTransitionTo(actor, seq, t, has_prior_q, &s);
  return s;
}

std::string EncodeHighWater(const HighWaterMarks& marks) {
  std::string s;
  Put<uint8_t>(&s, static_cast<uint8_t>(WalRecordType::kHighWater));
  Put(&s, static_cast<uint32_t>(marks.size()));
  for (const auto& [actor, next] : marks) {
    Put(&s, actor);
    Put(&s, next);
  }
  return s;
}

std::string EncodeIncarnation(const IncarnationStart& start) {
  std::string s;
  Put<uint8_t>(&s, static_cast<uint8_t>(WalRecordType::kIncarnation));
  Put(&s, start.actor);
  Put(&s, start.first_seq);
  return s;
}

std::string EncodeSeqAccounts(const SeqAccounts& accounts) {
  std::string s;
  Put<uint8_t>(&s, static_cast<uint8_t>(WalRecordType::kSeqAccounts));
  Put(&s, static_cast<uint32_t>(accounts.size()));
  for (const auto& [key, a] : accounts) {
    Put(&s, key.first);
    Put(&s, key.second);
    Put(&s, a.next_seq);
    Put(&s, a.accepted);
    Put(&s, a.rejected);
    Put(&s, a.gaps);
  }
  return s;
}

std::optional<WalRecord> DecodeWalRecord(std::string_view payload) {
  if (payload.empty()) return std::nullopt;
  const char* p = payload.data();
  const auto type = static_cast<WalRecordType>(Get<uint8_t>(p));
  if (type == WalRecordType::kTransition) {
    if (payload.size() != kTransitionBytes) return std::nullopt;
    WalTransition w;
    w.actor = Get<uint32_t>(p);
    w.seq = Get<uint64_t>(p);
    w.task = Get<int32_t>(p);
    w.terminal = Get<uint8_t>(p);
    w.has_prior_q = Get<uint8_t>(p) != 0;
    w.reward = Get<float>(p);
    w.prior_q = Get<float>(p);
    std::memcpy(w.obs.data(), p, 4 * kObsDim);
    std::memcpy(w.action.data(), p + 4 * kObsDim, 4 * kActDim);
    std::memcpy(w.next_obs.data(), p + 4 * (kObsDim + kActDim), 4 * kObsDim);
    return WalRecord(w);
  }
  if (type == WalRecordType::kHighWater) {
    if (payload.size() < 5) return std::nullopt;
    const uint32_t n = Get<uint32_t>(p);
    if (payload.size() != 5 + static_cast<size_t>(n) * 12) return std::nullopt;
    HighWaterMarks marks;
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t actor = Get<uint32_t>(p);
      marks[actor] = Get<uint64_t>(p);
    }
    return WalRecord(marks);
  }
  if (type == WalRecordType::kIncarnation) {
    if (payload.size() != 13) return std::nullopt;
    IncarnationStart start;
    start.actor = Get<uint32_t>(p);
    start.first_seq = Get<uint64_t>(p);
    return WalRecord(start);
  }
  if (type == WalRecordType::kSeqAccounts) {
    constexpr size_t kEntry = 4 + 5 * 8;
    if (payload.size() < 5) return std::nullopt;
    const uint32_t n = Get<uint32_t>(p);
    if (payload.size() != 5 + static_cast<size_t>(n) * kEntry) return std::nullopt;
    SeqAccounts accounts;
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t actor = Get<uint32_t>(p);
      const uint64_t first = Get<uint64_t>(p);
      SeqAccount& a = accounts[{actor, first}];
      a.next_seq = Get<uint64_t>(p);
      a.accepted = Get<uint64_t>(p);
      a.rejected = Get<uint64_t>(p);
      a.gaps = Get<uint64_t>(p);
    }
    return WalRecord(accounts);
  }
  return std::nullopt;
}

}  // namespace mtq::storage
