// Helpers shared by the replay and storage tests: deterministic transitions and temp dirs.
#ifndef MTQ_TESTS_COMMON_BATCHES_H_
#define MTQ_TESTS_COMMON_BATCHES_H_

#include <unistd.h>

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/batch.h"

namespace mtq::testing {

// A batch of n transitions whose values encode (task, tag + i) so that rows
// can be identified after sampling: obs[0] = tag + i, obs[1] = task. Every
// value is exact in float (powers of two), so FMA contraction at different
// inline sites cannot change a bit.
inline Batch MakeBatch(int n, int task, float tag, bool with_q = false) {
  Batch b;
  b.Resize(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < kObsDim; ++k) {
      b.obs[static_cast<size_t>(i) * kObsDim + k] = k == 0   ? tag + i
                                                    : k == 1 ? task
                                                             : 0.0078125f * k;
      b.next_obs[static_cast<size_t>(i) * kObsDim + k] = tag + i + 0.5f + 0.0009765625f * k;
    }
    for (int k = 0; k < kActDim; ++k) b.action[static_cast<size_t>(i) * kActDim + k] = -0.125f * k;
    b.reward[i] = 0.25f * i;
    b.terminal[i] = i % 3 == 0;
    b.task[i] = task;
  }
  if (with_q) {
    b.prior_q.resize(n);
    for (int i = 0; i < n; ++i) b.prior_q[i] = 0.5f + 0.0009765625f * i;
  }
  return b;
}

inline bool RowsEqualBitwise(const Batch& a, int i, const Batch& b, int j) {
  auto eq = [](const float* x, const float* y, size_t n) { return std::memcmp(x, y, 4 * n) == 0; };
  return eq(&a.obs[static_cast<size_t>(i) * kObsDim], &b.obs[static_cast<size_t>(j) * kObsDim],
            kObsDim) &&
         eq(&a.action[static_cast<size_t>(i) * kActDim],
            &b.action[static_cast<size_t>(j) * kActDim], kActDim) &&
         eq(&a.reward[i], &b.reward[j], 1) &&
         eq(&a.next_obs[static_cast<size_t>(i) * kObsDim],
            &b.next_obs[static_cast<size_t>(j) * kObsDim], kObsDim) &&
         a.terminal[i] == b.terminal[j] && a.task[i] == b.task[j];
}

inline bool BatchesEqualBitwise(const Batch& a, const Batch& b) {
  if (a.size != b.size || a.prior_q.size() != b.prior_q.size()) return false;
  for (int i = 0; i < a.size; ++i) {
    if (!RowsEqualBitwise(a, i, b, i)) return false;
  }
  return a.prior_q.empty() ||
         std::memcmp(a.prior_q.data(), b.prior_q.data(), 4 * a.prior_q.size()) == 0;
}

// A fresh directory under the test temp dir, removed at destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("mtq_replay_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string path() const { return path_.string(); }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace mtq::testing

#endif  // MTQ_TESTS_COMMON_BATCHES_H_
