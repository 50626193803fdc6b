#include "storage/batch_log.h"

#include <cstring>
#include <deque>

#include <spdlog/spdlog.h>

namespace mtq::storage {
namespace {

Wal::Options LogOptions(const std::string& dir) {
  Wal::Options o;
  o.dir = dir;
  o.segment_bytes = 1u << 20;  // fine-grained deletion: a 50-transition batch is ~17 KB
  o.flush_interval_ms = 200;
  o.max_buffer_bytes = 0;  // every record is written out inside Append
  return o;
}

// The bytes TransitionBatch grew by at its end (incarnation_first_seq: up to
// 7 bytes of alignment and 8 of value).
constexpr size_t kFieldAddedLater = 16;

// The CDR bytes of one record, with `zeros` zero bytes appended.
bool Decode(wire::TransitionBatchPubSubType& type, std::string_view payload, size_t zeros,
            wire::TransitionBatch* w) {
  eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<uint32_t>(payload.size() + zeros));
  std::memcpy(p.data, payload.data(), payload.size());
  std::memset(p.data + payload.size(), 0, zeros);
  p.length = static_cast<uint32_t>(payload.size() + zeros);
  try {
    return type.deserialize(&p, w);
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

BatchLog::BatchLog(const std::string& dir, size_t keep) : wal_(LogOptions(dir)), keep_(keep) {}

std::vector<wire::TransitionBatch> BatchLog::Recover() {
  std::deque<wire::TransitionBatch> newest;
  uint64_t unreadable = 0;
  wire::TransitionBatchPubSubType type;
  wal_.Recover([&](std::string_view payload) -> std::optional<Wal::Key> {
    const Wal::Key key{0, next_ordinal_++};
    wire::TransitionBatch w;
    // Batches logged before TransitionBatch.incarnation_first_seq existed end
    // where it would start: decoded with zeros after them, it reads as 0 (not
    // known), as the field means for them.
    const bool ok = Decode(type, payload, 0, &w) || Decode(type, payload, kFieldAddedLater, &w);
    if (!ok) {
      ++unreadable;
      return key;
    }
    newest.push_back(std::move(w));
    if (newest.size() > keep_) newest.pop_front();
    return key;
  });
  if (unreadable > 0) {
    spdlog::warn("actor log {}: {} records did not decode; skipped", dir(), unreadable);
  }
  return {std::make_move_iterator(newest.begin()), std::make_move_iterator(newest.end())};
}

void BatchLog::Append(const wire::TransitionBatch& w) {
  wire::TransitionBatchPubSubType type;
  auto& sample = const_cast<wire::TransitionBatch&>(w);  // serialize() takes void*
  const uint32_t size = type.getSerializedSizeProvider(&sample)();
  if (size > Wal::kMaxRecordBytes) {
    if (too_large_++ == 0) {
      spdlog::warn(
          "actor log {}: a {}-byte batch is over the {}-byte record limit; such batches "
          "are not logged (lower actor.transitions_per_message)",
          dir(), size, Wal::kMaxRecordBytes);
    }
    return;
  }
  eprosima::fastrtps::rtps::SerializedPayload_t p(size);
  if (!type.serialize(&sample, &p)) throw std::runtime_error("actor log: cannot serialize a batch");
  // A full or failing disk must not stop the actor: the batch still goes to
  // DDS, it is only not durable.
  try {
    wal_.Append(std::string_view(reinterpret_cast<const char*>(p.data), p.length),
                Wal::Key{0, next_ordinal_++});
  } catch (const std::exception& e) {
    if (write_errors_++ == 0) {
      spdlog::error("actor log {}: {}; batches are not logged while this lasts", dir(), e.what());
    }
    return;
  }
  // Every quarter of the window, drop the segments that hold only older batches.
  if (next_ordinal_ > keep_ && next_ordinal_ % std::max<size_t>(1, keep_ / 4) == 0) {
    wal_.DeleteEvictedSegments({next_ordinal_ - keep_});
  }
}

}  // namespace mtq::storage
