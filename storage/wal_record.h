// The ReplayStore's WAL record payloads (one job: encode/decode them).
//   kTransition: u8 type=1, u32 actor, u64 seq, i32 task, u8 terminal,
//                u8 has_prior_q, f32 reward, f32 prior_q, f32 obs[39],
//                f32 action[4], f32 next_obs[39]        (355 bytes)
//   kHighWater:  u8 type=2, u32 n, n x (u32 actor, u64 next_seq)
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

enum class WalRecordType : uint8_t { kTransition = 1, kHighWater = 2 };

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

// nullopt if the payload is malformed.
using WalRecord = std::variant<WalTransition, HighWaterMarks>;
std::optional<WalRecord> DecodeWalRecord(std::string_view payload);

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_WAL_RECORD_H_
