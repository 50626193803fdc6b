// Table: a FIFO ring of transitions with a fixed capacity, stored in flat
// arrays allocated once at construction (no per-item heap allocation). When
// full, an insert overwrites the oldest item. Not thread-safe: the owner
// (ReplayStore) serialises access.
#ifndef MTQ_REPLAY_SERVER_TABLE_H_
#define MTQ_REPLAY_SERVER_TABLE_H_

#include <cstddef>
#include <cstdint>
#include <memory>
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

// A read-only table (the prior dataset, the demonstrations) with the items of
// each task indexed, for task-balanced sampling. Not thread-safe, like Table.
class TaskIndexedTable {
 public:
  // Replaces the contents. data must be valid: task ids in [0, num_tasks).
  void Load(const Batch& data, int num_tasks);
  bool empty() const { return table_ == nullptr; }
  int64_t size() const { return table_ ? table_->size() : 0; }
  int64_t size(int task) const {
    return task < static_cast<int>(index_.size())
               ? static_cast<int64_t>(index_[static_cast<size_t>(task)].size())
               : 0;
  }
  bool has_q() const { return has_q_; }
  // Item j of task `task` into row out_row of out (as Table::Get).
  void Get(int task, int64_t j, Batch* out, int out_row) const {
    table_->Get(index_[static_cast<size_t>(task)][static_cast<size_t>(j)], out, out_row);
  }
  // Item i in load order.
  void GetInOrder(int64_t i, Batch* out, int out_row) const { table_->Get(i, out, out_row); }

 private:
  std::unique_ptr<Table> table_;             // null until loaded with items
  std::vector<std::vector<int64_t>> index_;  // task -> items of table_
  bool has_q_ = false;
};

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_TABLE_H_
