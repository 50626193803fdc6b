#include "core/nn/two_lanes.h"

#include <chrono>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace mtq::nn {

namespace {

// How long a lane that runs out of work polls for the other before it sleeps:
// a phase of the update lasts 0.1-1 ms, and a futex wake-up costs tens of
// microseconds, so a short spin keeps the handover cheap without burning a
// core while the learner waits for samples.
constexpr auto kSpin = std::chrono::microseconds(200);

template <typename Ready>
bool SpinUntil(Ready ready) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (int i = 0;; ++i) {
    if (ready()) return true;
    if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) return false;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
}

}  // namespace

TwoLanes::TwoLanes(int lanes) {
  if (lanes != 1 && lanes != 2)
    throw std::invalid_argument("TwoLanes: " + std::to_string(lanes) + " lanes (1 or 2)");
  if (lanes == 2) {
    Eigen::initParallel();  // Eigen's GEMM is then called from two threads at once
    helper_ = std::thread([this] { HelperLoop(); });
  }
}

TwoLanes::~TwoLanes() {
  if (!helper_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  posted_cv_.notify_one();
  helper_.join();
}

void TwoLanes::Post(void (*fn)(void*), void* arg) {
  fn_ = fn;
  arg_ = arg;
  error_ = nullptr;
  {
    // Under the mutex: a helper between its check and its wait cannot miss it.
    std::lock_guard<std::mutex> lock(mu_);
    posted_.fetch_add(1, std::memory_order_release);
  }
  posted_cv_.notify_one();
}

std::exception_ptr TwoLanes::Wait() {
  const uint64_t want = posted_.load(std::memory_order_relaxed);
  const auto done = [&] { return done_.load(std::memory_order_acquire) >= want; };
  if (!SpinUntil(done)) {
    std::unique_lock<std::mutex> lock(mu_);
    done_cv_.wait(lock, done);
  }
  return error_;
}

void TwoLanes::HelperLoop() {
  for (uint64_t seen = 0;; ++seen) {
    const auto posted = [&] { return posted_.load(std::memory_order_acquire) > seen; };
    if (!SpinUntil(posted)) {
      std::unique_lock<std::mutex> lock(mu_);
      posted_cv_.wait(lock, [&] { return stop_ || posted(); });
      if (stop_ && !posted()) return;
    }
    try {
      fn_(arg_);
    } catch (...) {
      error_ = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_.store(seen + 1, std::memory_order_release);
    }
    done_cv_.notify_one();
  }
}

}  // namespace mtq::nn
