// Table: a FIFO ring of transitions with a fixed capacity, stored in flat
// arrays allocated once at construction (no per-item heap allocation). When
// full, an insert overwrites the oldest item. Not thread-safe: the owner
// (ReplayStore) serialises access.
#ifndef MTQ_REPLAY_SERVER_TABLE_H_
#define MTQ_REPLAY_SERVER_TABLE_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/batch.h"

namespace mtq::replay {

class Table {
 public:
  explicit Table(int64_t capacity);

  // Appends one transition; evicts the oldest when full. Returns true when an
  // item was evicted.
  bool Insert(const TransitionView& t);

  int64_t capacity() const { return capacity_; }
  int64_t size() const { return size_; }
  // Items ever inserted; item ordinals run 0..inserted()-1.
  uint64_t inserted() const { return inserted_; }
  // Ordinal of the oldest item still held (== inserted() - size()).
  uint64_t first_ordinal() const { return inserted_ - static_cast<uint64_t>(size_); }

  // Copies item i (0 = oldest, size()-1 = newest) into row `out_row` of out,
  // which must already be sized (out->Resize). prior_q is written only when
  // out->prior_q is non-empty.
  void Get(int64_t i, Batch* out, int out_row) const;
  // Item i as a view into the table's storage (valid until the next Insert).
  TransitionView View(int64_t i) const;

 private:
  int64_t Slot(int64_t i) const { return (head_ + i) % capacity_; }

  int64_t capacity_;
  int64_t head_ = 0;  // slot of the oldest item
  int64_t size_ = 0;
  uint64_t inserted_ = 0;
  std::vector<float> obs_, action_, reward_, next_obs_, prior_q_;
  std::vector<uint8_t> terminal_;
  std::vector<int32_t> task_;
};

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_TABLE_H_
