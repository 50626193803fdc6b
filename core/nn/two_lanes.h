// Two lanes of work for one computation: the calling thread and one helper
// thread that lives as long as the TwoLanes. Run(a, b) runs a here and b on the
// helper and returns when both are done; with one lane it runs a, then b, on
// the caller. Work given to the two lanes of one Run must touch disjoint data:
// then every value computed is the same with one lane or two (MtSac's update,
// which single lives replay in lockstep, relies on it).
#ifndef MTQ_CORE_NN_TWO_LANES_H_
#define MTQ_CORE_NN_TWO_LANES_H_

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>

namespace mtq::nn {

class TwoLanes {
 public:
  explicit TwoLanes(int lanes = 1);  // 1 or 2; throws std::invalid_argument otherwise
  ~TwoLanes();
  TwoLanes(const TwoLanes&) = delete;
  TwoLanes& operator=(const TwoLanes&) = delete;

  int lanes() const { return helper_.joinable() ? 2 : 1; }

  // Rethrows the exception of a, else of b, once both lanes are done (with one
  // lane, an exception from a skips b).
  template <typename A, typename B>
  void Run(A&& a, B&& b) {
    if (!helper_.joinable()) {
      a();
      b();
      return;
    }
    // The helper calls b through a type-erased pointer; Invoke restores its type
    // (const included).
    Post(&Invoke<std::remove_reference_t<B>>, const_cast<void*>(static_cast<const void*>(&b)));
    std::exception_ptr error_a;
    try {
      a();
    } catch (...) {
      error_a = std::current_exception();
    }
    std::exception_ptr error_b = Wait();
    if (error_a) std::rethrow_exception(error_a);
    if (error_b) std::rethrow_exception(error_b);
  }

 private:
  template <typename F>
  static void Invoke(void* f) {
    (*static_cast<F*>(f))();
  }
  void Post(void (*fn)(void*), void* arg);
  std::exception_ptr Wait();
  void HelperLoop();

  // The posted work; written by the caller before posted_ is raised, read by
  // the helper after it sees the new value (release/acquire on posted_).
  void (*fn_)(void*) = nullptr;
  void* arg_ = nullptr;
  std::exception_ptr error_;  // the helper's, read by the caller after done_
  std::atomic<uint64_t> posted_{0}, done_{0};
  bool stop_ = false;  // under mu_
  std::mutex mu_;
  std::condition_variable posted_cv_, done_cv_;
  std::thread helper_;
};

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_TWO_LANES_H_
