// mtq-bench transport subcommands (bench/dds_bench.cc).
#ifndef MTQ_BENCH_DDS_BENCH_H_
#define MTQ_BENCH_DDS_BENCH_H_

#include <string>

namespace mtq::bench {

int DdsLatency(int argc, char** argv, const std::string& cmdline);
int DdsSink(int argc, char** argv);  // spawned by DdsLatency
int DdsThroughput(int argc, char** argv, const std::string& cmdline);

}  // namespace mtq::bench

#endif  // MTQ_BENCH_DDS_BENCH_H_
