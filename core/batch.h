// A batch of transitions in sample-major flat arrays: the one exchange format
// between the replay server, the learner and the discriminator. Sample i's
// observation is obs[i * kObsDim .. (i + 1) * kObsDim). Viewed as Eigen
// column-major (kObsDim x size) matrices with no copy.
#ifndef MTQ_CORE_BATCH_H_
#define MTQ_CORE_BATCH_H_

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace mtq {

inline constexpr int kObsDim = 39;     // Meta-World v2 observation
inline constexpr int kActDim = 4;      // xyz mocap delta + gripper
inline constexpr int kGoalBegin = 36;  // obs[36:39] is the goal

struct Batch {
  int size = 0;
  std::vector<float> obs;         // size * kObsDim
  std::vector<float> action;      // size * kActDim
  std::vector<float> reward;      // size
  std::vector<float> next_obs;    // size * kObsDim
  std::vector<uint8_t> terminal;  // size; 1 = true terminal (no bootstrap)
  std::vector<int32_t> task;      // size; task id 0..num_tasks-1
  std::vector<float> prior_q;     // size or empty: normalised prior-critic Q
  // Rows [0, demo_count) are demonstrations (the replay server's demo table):
  // the learner's behaviour-cloning term reads them.
  int demo_count = 0;

  void Resize(int n) {
    size = n;
    demo_count = std::min(demo_count, n);
    obs.resize(static_cast<size_t>(n) * kObsDim);
    action.resize(static_cast<size_t>(n) * kActDim);
    reward.resize(n);
    next_obs.resize(static_cast<size_t>(n) * kObsDim);
    terminal.resize(n);
    task.resize(n);
  }
};

// Copies item i of src into item j of dst (both already sized); prior_q too
// when dst has one (0 where src has none).
inline void CopyItem(const Batch& src, int64_t i, Batch* dst, int64_t j) {
  std::copy_n(&src.obs[i * kObsDim], kObsDim, &dst->obs[j * kObsDim]);
  std::copy_n(&src.next_obs[i * kObsDim], kObsDim, &dst->next_obs[j * kObsDim]);
  std::copy_n(&src.action[i * kActDim], kActDim, &dst->action[j * kActDim]);
  dst->reward[j] = src.reward[i];
  dst->terminal[j] = src.terminal[i];
  dst->task[j] = src.task[i];
  if (!dst->prior_q.empty()) dst->prior_q[j] = src.prior_q.empty() ? 0.f : src.prior_q[i];
}

// Items idx of src, in that order (prior_q too when src has it).
inline Batch Subset(const Batch& src, const std::vector<int64_t>& idx) {
  Batch out;
  out.Resize(static_cast<int>(idx.size()));
  if (!src.prior_q.empty()) out.prior_q.resize(idx.size());
  for (size_t j = 0; j < idx.size(); ++j) CopyItem(src, idx[j], &out, static_cast<int64_t>(j));
  return out;
}

// One transition, pointing into caller-owned memory (a Batch row, a record).
struct TransitionView {
  const float* obs = nullptr;     // kObsDim values
  const float* action = nullptr;  // kActDim values
  float reward = 0;
  const float* next_obs = nullptr;  // kObsDim values
  uint8_t terminal = 0;
  int32_t task = 0;
  float prior_q = 0;  // 0 when the source carries none
};

// Row `row` of `b` (prior_q = 0 when the batch has none).
inline TransitionView RowOf(const Batch& b, int row) {
  TransitionView t;
  t.obs = b.obs.data() + static_cast<size_t>(row) * kObsDim;
  t.action = b.action.data() + static_cast<size_t>(row) * kActDim;
  t.reward = b.reward[row];
  t.next_obs = b.next_obs.data() + static_cast<size_t>(row) * kObsDim;
  t.terminal = b.terminal[row];
  t.task = b.task[row];
  t.prior_q = b.prior_q.empty() ? 0.f : b.prior_q[row];
  return t;
}

// The largest magnitude a transition value may have. Real ones are positions
// in metres, actions in [-1, 1], rewards up to 10 and Q values in the
// hundreds; one of 1e30 is finite, yet squared in a loss it is inf.
inline constexpr float kMaxTransitionMagnitude = 1e6f;

// "non_finite", "implausible_value" (finite, beyond kMaxTransitionMagnitude)
// or nullptr when x may be learned from: the value check of every receiver.
inline const char* TransitionValueFault(float x) {
  if (!std::isfinite(x)) return "non_finite";
  if (std::fabs(x) > kMaxTransitionMagnitude) return "implausible_value";
  return nullptr;
}

// Goal masking (the ablation): zeroes obs[36:39] and next_obs[36:39] of every item.
inline void MaskGoals(Batch* b) {
  for (int i = 0; i < b->size; ++i) {
    for (int k = kGoalBegin; k < kObsDim; ++k) {
      b->obs[static_cast<size_t>(i) * kObsDim + k] = 0;
      b->next_obs[static_cast<size_t>(i) * kObsDim + k] = 0;
    }
  }
}

}  // namespace mtq

#endif  // MTQ_CORE_BATCH_H_
