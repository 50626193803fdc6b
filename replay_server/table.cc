#include "replay_server/table.h"

#include <algorithm>
#include <stdexcept>

namespace mtq::replay {

Table::Table(int64_t capacity) : capacity_(capacity) {
  if (capacity <= 0) throw std::invalid_argument("Table capacity must be > 0");
  const size_t n = static_cast<size_t>(capacity);
  obs_.resize(n * kObsDim);
  action_.resize(n * kActDim);
  reward_.resize(n);
  next_obs_.resize(n * kObsDim);
  prior_q_.resize(n);
  terminal_.resize(n);
  task_.resize(n);
}

bool Table::Insert(const TransitionView& t) {
  bool evicted = false;
  int64_t slot;
  if (size_ == capacity_) {
    slot = head_;  // overwrite the oldest
    head_ = (head_ + 1) % capacity_;
    evicted = true;
  } else {
    slot = Slot(size_);
    ++size_;
  }
  const size_t s = static_cast<size_t>(slot);
  std::copy(t.obs, t.obs + kObsDim, obs_.begin() + s * kObsDim);
  std::copy(t.action, t.action + kActDim, action_.begin() + s * kActDim);
  reward_[s] = t.reward;
  std::copy(t.next_obs, t.next_obs + kObsDim, next_obs_.begin() + s * kObsDim);
  terminal_[s] = t.terminal;
  task_[s] = t.task;
  prior_q_[s] = t.prior_q;
  ++inserted_;
  return evicted;
}

TransitionView Table::View(int64_t i) const {
  const size_t s = static_cast<size_t>(Slot(i));
  TransitionView t;
  t.obs = obs_.data() + s * kObsDim;
  t.action = action_.data() + s * kActDim;
  t.reward = reward_[s];
  t.next_obs = next_obs_.data() + s * kObsDim;
  t.terminal = terminal_[s];
  t.task = task_[s];
  t.prior_q = prior_q_[s];
  return t;
}

void Table::Get(int64_t i, Batch* out, int out_row) const {
  if (i < 0 || i >= size_) throw std::out_of_range("Table::Get index out of range");
  const TransitionView t = View(i);
  const size_t r = static_cast<size_t>(out_row);
  std::copy(t.obs, t.obs + kObsDim, out->obs.begin() + r * kObsDim);
  std::copy(t.action, t.action + kActDim, out->action.begin() + r * kActDim);
  out->reward[r] = t.reward;
  std::copy(t.next_obs, t.next_obs + kObsDim, out->next_obs.begin() + r * kObsDim);
  out->terminal[r] = t.terminal;
  out->task[r] = t.task;
  if (!out->prior_q.empty()) out->prior_q[r] = t.prior_q;
}

void TaskIndexedTable::Load(const Batch& data, int num_tasks) {
  index_.assign(static_cast<size_t>(num_tasks), {});
  table_.reset();
  has_q_ = !data.prior_q.empty();
  if (data.size == 0) return;
  table_ = std::make_unique<Table>(data.size);
  for (int i = 0; i < data.size; ++i) {
    const TransitionView t = RowOf(data, i);
    table_->Insert(t);
    index_[static_cast<size_t>(t.task)].push_back(i);
  }
}

}  // namespace mtq::replay
