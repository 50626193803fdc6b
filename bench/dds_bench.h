// mtq-bench transport subcommands (bench/dds_bench.cc). Their flags are
// declared in bench/mtq_bench.cc (CLI11) and arrive here parsed.
#ifndef MTQ_BENCH_DDS_BENCH_H_
#define MTQ_BENCH_DDS_BENCH_H_

#include <cstdint>
#include <string>
#include <vector>

namespace mtq::bench {

// A domain id of its own for this bench process (150..219 by pid).
uint32_t DefaultDomain();

struct LatencyOptions {
  std::vector<int> actors = {1, 2, 4};  // sink counts, one run each
  int samples = 200;
  int warmup = 10;
  int period_ms = 50;
  uint32_t domain = DefaultDomain();
  std::string security;  // a `launch/mtq security init` folder with a bench-0 identity; "" = off
  std::string spawn_prefix;  // before each sink's command line (another host: hosts.sh exec)
  bool json = false;
};
int DdsLatency(const LatencyOptions& o, const std::string& cmdline);

struct SinkOptions {
  uint32_t domain = 0;
  uint32_t id = 0;
  std::string security;
};
int DdsSink(const SinkOptions& o);  // spawned by DdsLatency

struct ThroughputOptions {
  double seconds = 10;
  int batch = 50;
  std::vector<std::string> persist = {"on", "off"};
  uint32_t domain = DefaultDomain();
  std::string replay_bin;    // empty: mtq-replay beside this binary
  std::string run_root;      // empty: <repo>/runs
  std::string security;      // as LatencyOptions (the replay uses replay-0)
  std::string spawn_prefix;  // before the replay's command line
  bool json = false;
};
int DdsThroughput(const ThroughputOptions& o, const std::string& cmdline);

}  // namespace mtq::bench

#endif  // MTQ_BENCH_DDS_BENCH_H_
