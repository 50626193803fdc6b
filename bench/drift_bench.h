// mtq-bench drift: how far bf16 products take an MT-SAC update's numbers from
// fp32's, beside how far two fp32 backends (Eigen, OpenBLAS: other summation
// orders) drift apart on the same batches.
#ifndef MTQ_BENCH_DRIFT_BENCH_H_
#define MTQ_BENCH_DRIFT_BENCH_H_

#include <string>
#include <vector>

namespace mtq::bench {

struct DriftOptions {
  int batch = 256, tasks = 7;
  std::vector<int> at = {1, 100, 1000};  // updates after which to compare
  bool json = false;
};

int Drift(const DriftOptions& o, const std::string& cmdline);

}  // namespace mtq::bench

#endif  // MTQ_BENCH_DRIFT_BENCH_H_
