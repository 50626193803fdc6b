// Selector: picks which item of a table (or which task) a sample takes.
// One job: map a population size to an index. Uniform is the only one today;
// the interface leaves room for prioritized/FIFO/LIFO selectors (Reverb's
// ItemSelector), which would also hear about inserts and removals.
#ifndef MTQ_REPLAY_SERVER_SELECTOR_H_
#define MTQ_REPLAY_SERVER_SELECTOR_H_

#include <cstdint>
#include <memory>
#include <random>

namespace mtq::replay {

class Selector {
 public:
  virtual ~Selector() = default;
  // An index in [0, size); size > 0. Not thread-safe (owner serialises).
  virtual int64_t Select(int64_t size) = 0;
  // Hooks for stateful selectors (priorities, FIFO order); no-ops by default.
  virtual void OnInsert(int64_t /*ordinal*/) {}
  virtual void OnRemove(int64_t /*ordinal*/) {}
};

// Uniform over [0, size) with a seeded std::mt19937_64: the same seed gives
// the same sequence (on the same standard library).
class UniformSelector : public Selector {
 public:
  explicit UniformSelector(uint64_t seed) : rng_(seed) {}
  int64_t Select(int64_t size) override {
    return std::uniform_int_distribution<int64_t>(0, size - 1)(rng_);
  }

 private:
  std::mt19937_64 rng_;
};

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_SELECTOR_H_
