// Finite-difference gradient checking helpers for the learning tests.
#ifndef MTQ_TESTS_LEARNING_GRAD_CHECK_H_
#define MTQ_TESTS_LEARNING_GRAD_CHECK_H_

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/nn/mlp.h"

namespace mtq::test {

// Central differences of loss() w.r.t. up to max_checks coordinates of p
// (spread over the vector), compared with the analytic gradient g (copied
// before the call). float32 forward passes: |a - n| <= atol + rtol * max(|a|, |n|).
// Returns the number of mismatching coordinates (reported with gtest).
inline int CheckGradient(const std::string& what, nn::Vec* p, const nn::Vec& g,
                         const std::function<float()>& loss, int max_checks = 40, float h = 1e-3f,
                         float rtol = 3e-2f, float atol = 2e-3f) {
  EXPECT_EQ(p->size(), g.size()) << what;
  const int n = static_cast<int>(p->size());
  if (n == 0) return 0;
  const int step = std::max(1, n / max_checks);
  int bad = 0, checked = 0;
  auto fd = [&](int i, float hh) {
    const float orig = (*p)(i);
    (*p)(i) = orig + hh;
    const double lp = loss();
    (*p)(i) = orig - hh;
    const double lm = loss();
    (*p)(i) = orig;
    return (lp - lm) / (2.0 * hh);
  };
  auto close = [&](double num, double ana) {
    return std::fabs(num - ana) <= atol + rtol * std::max(std::fabs(num), std::fabs(ana));
  };
  for (int i = (n > max_checks ? 7 % step : 0); i < n; i += step) {
    const double ana = g(i);
    ++checked;
    // ReLU / min kinks within +-h make one difference wrong: a coordinate
    // passes when the difference at h or at a smaller step agrees.
    const double n1 = fd(i, h);
    if (close(n1, ana)) continue;
    const double n2 = fd(i, h / 3), n3 = fd(i, h / 10);
    if (close(n2, ana) || close(n3, ana)) continue;
    const double n4 = fd(i, h / 30);
    if (close(n4, ana)) continue;
    ++bad;
    ADD_FAILURE() << what << "[" << i << "]: analytic " << ana << " numeric " << n1 << " / " << n2
                  << " / " << n3 << " / " << n4;
    if (bad > 5) break;
  }
  EXPECT_GT(checked, 0) << what;
  return bad;
}

}  // namespace mtq::test

#endif  // MTQ_TESTS_LEARNING_GRAD_CHECK_H_
