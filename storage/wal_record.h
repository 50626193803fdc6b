// The ReplayStore's WAL record payloads (one job: encode/decode them).
//   kTransition: u8 type=1, u32 actor, u64 seq, i32 task, u8 terminal,
//                u8 has_prior_q, f32 reward, f32 prior_q, f32 obs[39],
//                f32 action[4], f32 next_obs[39]        (355 bytes)
//   kHighWater:  u8 type=2, u32 n, n x (u32 actor, u64 next_seq)
//   kIncarnation: u8 type=3, u32 actor, u64 first_seq   (an actor (re)started)
//   kSeqAccounts: u8 type=4, u32 n, n x (u32 actor, u64 first_seq, u64 next_seq,
//                u64 accepted, u64 rejected, u64 gaps)   (a segment's preamble)
// All little-endian.
#ifndef MTQ_STORAGE_WAL_RECORD_H_
#define MTQ_STORAGE_WAL_RECORD_H_

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "core/batch.h"

namespace mtq::storage {

enum class WalRecordType : uint8_t {
  kTransition = 1,
  kHighWater = 2,
  kIncarnation = 3,
  kSeqAccounts = 4
};

struct WalTransition {
  uint32_t actor = 0;
  uint64_t seq = 0;
  bool has_prior_q = false;
  int32_t task = 0;
  uint8_t terminal = 0;
  float reward = 0;
  float prior_q = 0;
  std::array<float, kObsDim> obs{};
  std::array<float, kActDim> action{};
  std::array<float, kObsDim> next_obs{};
  // A view into this record (valid while it lives).
  TransitionView View() const;
};

// actor -> next expected sequence number
using HighWaterMarks = std::map<uint32_t, uint64_t>;

std::string EncodeTransition(uint32_t actor, uint64_t seq, const TransitionView& t,
                             bool has_prior_q);
// The same into *out (cleared first; its capacity is reused: no allocation
// once it has grown).
void EncodeTransitionTo(uint32_t actor, uint64_t seq, const TransitionView& t, bool has_prior_q,
                        std::string* out);
std::string EncodeHighWater(const HighWaterMarks& marks);

// The start of an actor incarnation: its transitions from first_seq on are
// counted apart from the earlier ones'.
struct IncarnationStart {
  uint32_t actor = 0;
  uint64_t first_seq = 0;
  bool operator==(const IncarnationStart& o) const {
    return actor == o.actor && first_seq == o.first_seq;
  }
};
std::string EncodeIncarnation(const IncarnationStart& start);

// What the store took of one actor incarnation's seqs [first_seq, next_seq):
// accepted (stored, evicted since or not) + rejected (invalid rows) + gaps
// (never received) = next_seq - first_seq.
struct SeqAccount {
  uint64_t next_seq = 0;
  uint64_t accepted = 0;
  uint64_t rejected = 0;
  uint64_t gaps = 0;
  bool operator==(const SeqAccount& o) const {
    return next_seq == o.next_seq && accepted == o.accepted && rejected == o.rejected &&
           gaps == o.gaps;
  }
};
// (actor, first_seq) -> its account
using SeqAccounts = std::map<std::pair<uint32_t, uint64_t>, SeqAccount>;
std::string EncodeSeqAccounts(const SeqAccounts& accounts);

// nullopt if the payload is malformed.
using WalRecord = std::variant<WalTransition, HighWaterMarks, IncarnationStart, SeqAccounts>;
std::optional<WalRecord> DecodeWalRecord(std::string_view payload);

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_WAL_RECORD_H_
