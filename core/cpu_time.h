// The calling thread's CPU time: what a timing loop on a shared machine
// counts, so that another process's burst does not land in its figure.
#ifndef MTQ_CORE_CPU_TIME_H_
#define MTQ_CORE_CPU_TIME_H_

#include <time.h>

namespace mtq {

inline double ThreadCpuSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace mtq

#endif  // MTQ_CORE_CPU_TIME_H_
