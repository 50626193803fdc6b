// mtq-bench: micro-benchmarks of the learning core.
//   mtq-bench learner --batch B --hidden H --layers L --tasks T --threads N
//                     [--updates U] [--warmup W] [--v1] [--embedding SINE|ONE_HOT|LEARNED] [--json]
// prints MT-SAC updates/s and achieved GFLOP/s next to a measured Eigen GEMM
// peak (256x256x256, float32) on the same machine, and the command line.
//   mtq-bench drift [--batch B] [--at 1,100,1000]: bf16 against fp32 after N updates
//   mtq-bench dds-latency | dds-throughput ...: transport benchmarks, see bench/dds_bench.cc.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Core>

#include "bench/dds_bench.h"
#include "bench/drift_bench.h"
#include "bench/synthetic_batches.h"
#include "core/batch.h"
#include "core/cli.h"
#include "core/nn/gemm.h"
#include "core/nn/random.h"
#include "rl/sac.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The CPU's vector extensions, as /proc/cpuinfo names them.
std::string VectorExtensions() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::string out;
    std::istringstream words(line.substr(line.find(':') + 1));
    for (std::string w; words >> w;) {
      if (w == "avx2" || w == "fma" || w == "avx512f" || w == "avx512bw" || w == "avx512vl" ||
          w == "avx512_bf16" || w == "avx_vnni") {
        out += (out.empty() ? "" : " ") + w;
      }
    }
    return out;
  }
  return "";
}

struct LearnerOptions {
  int batch = 256, hidden = 256, layers = 2, tasks = 7, threads = 1, updates = 300, warmup = 30;
  bool json = false, v1 = false;
  std::string embedding = "SINE";
  std::string gemm = "auto";
};

int Learner(const LearnerOptions& o, const std::string& cmdline) {
  const int batch = o.batch, hidden = o.hidden, layers = o.layers, tasks = o.tasks,
            threads = o.threads, updates = o.updates, warmup = o.warmup;
  const bool json = o.json, v1 = o.v1;
  const std::string& embedding = o.embedding;
  // The sgemm peak of every backend first, in this process, so the update's
  // figure has its yardstick beside it.
  std::string peaks;
  double best_peak = 0, peak = 0;
  for (const mtq::nn::GemmBackend b : mtq::nn::AvailableGemmBackends()) {
    const double p = mtq::nn::SgemmPeakGflops(b, 256);
    char item[64];
    std::snprintf(item, sizeof item, "%s\"%s\": %.1f", peaks.empty() ? "" : ", ",
                  mtq::nn::GemmBackendName(b), p);
    peaks += item;
    best_peak = std::max(best_peak, p);
  }
  mtq::config::SacConfig cfg;
  cfg.set_batch_size(batch);
  cfg.set_hidden(hidden);
  cfg.set_layers(layers);
  cfg.set_num_tasks(tasks);
  cfg.set_version(v1 ? mtq::config::SacConfig::V1 : mtq::config::SacConfig::V2);
  cfg.set_embedding(mtq::rl::ParseEmbeddingName(embedding));
  mtq::rl::MtSac sac(cfg, 0);
  sac.set_threads(threads);
  mtq::nn::GemmBackend backend = mtq::nn::GemmBackend::kEigen;
  std::string why = "--gemm";
  if (o.gemm == "auto") {
    const mtq::nn::GemmChoice c = mtq::nn::FastestGemm(sac.LayerSizes(), batch);
    backend = c.backend;
    why = "auto: " + c.why;
  } else if (!mtq::nn::ParseGemmBackend(o.gemm, &backend) || !mtq::nn::GemmAvailable(backend)) {
    std::fprintf(stderr, "mtq-bench: gemm backend %s is not available here: %s\n", o.gemm.c_str(),
                 mtq::nn::GemmUnavailableWhy(backend).c_str());
    return 2;
  }
  mtq::nn::SetGemmBackend(backend);
  peak = mtq::nn::SgemmPeakGflops(backend, 256);
  const char* blas = mtq::nn::GemmBackendName(backend);

  // Batches from a dataset in memory (as the PyTorch yardstick draws them).
  mtq::bench::SyntheticBatches data(20000, tasks, 0);
  mtq::Batch b;
  auto gather = [&] { data.Next(batch, &b); };
  for (int i = 0; i < warmup; ++i) {
    gather();
    sac.UpdateInPlace(b);
  }
  const auto t0 = Clock::now();
  const std::clock_t c0 = std::clock();
  for (int i = 0; i < updates; ++i) {
    gather();
    sac.UpdateInPlace(b);
  }
  const double secs = Seconds(t0, Clock::now());
  const double cpu_secs = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double ups = updates / secs;
  const double gflop_per_update = 2.0 * static_cast<double>(sac.MacsPerUpdate(batch)) / 1e9;
  const double gflops = gflop_per_update * ups;
  if (json) {
    std::printf(
        "{\"bench\": \"learner\", \"algo\": \"mt-sac-%s\", \"batch\": %d, \"hidden\": %d, "
        "\"layers\": %d, \"tasks\": %d, \"threads\": %d, \"gemm\": "
        "\"%s\", \"precision\": \"%s\", \"embedding\": \"%s\", \"updates\": %d, \"seconds\": %.3f, "
        "\"cpu_seconds\": %.3f, "
        "\"updates_per_s\": %.1f, "
        "\"gflop_per_update\": %.4f, \"gflops\": %.1f, \"gemm_peak_gflops_256\": %.1f, "
        "\"fraction_of_peak\": %.3f, \"backend\": \"%s\", \"sgemm_peaks_gflops_256\": {%s}, "
        "\"best_sgemm_peak_gflops\": %.1f, \"fraction_of_best_peak\": %.3f, "
        "\"vector_extensions\": \"%s\", \"cmd\": \"%s\"}\n",
        v1 ? "v1" : "v2", batch, hidden, layers, tasks, threads, blas,
        mtq::nn::GemmPrecision(backend), embedding.c_str(), updates, secs, cpu_secs, ups,
        gflop_per_update, gflops, peak, gflops / peak, blas, peaks.c_str(), best_peak,
        gflops / best_peak, VectorExtensions().c_str(), cmdline.c_str());
  } else {
    std::printf("command: %s\n", cmdline.c_str());
    std::printf(
        "MT-SAC %s: batch %d, hidden %dx%d, tasks %d, embedding %s, threads %d, products by %s\n",
        v1 ? "v1" : "v2", batch, hidden, layers, tasks, embedding.c_str(), threads, blas);
    std::printf("  %.1f updates/s (%.3f ms/update, %d updates in %.3f s wall, %.3f s CPU)\n", ups,
                1e3 / ups, updates, secs, cpu_secs);
    std::printf("  %.3f GFLOP/update -> %.1f GFLOP/s achieved\n", gflop_per_update, gflops);
    std::printf(
        "  %s sgemm peak 256x256x256: %.1f GFLOP/s (achieved = %.0f%% of it); best "
        "backend's %.1f (%.0f%%); all: {%s}\n",
        blas, peak, 100.0 * gflops / peak, best_peak, 100.0 * gflops / best_peak, peaks.c_str());
    std::printf("  backend: %s (%s); CPU vector extensions: %s\n", blas, why.c_str(),
                VectorExtensions().c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string cmdline;
  for (int i = 0; i < argc; ++i) {
    if (i) cmdline += ' ';
    cmdline += argv[i];
  }
  CLI::App app("Micro-benchmarks of the learning core and the DDS transport.", "mtq-bench");
  app.require_subcommand(1);
  mtq::UseLastOfRepeatedFlags(&app);
  const auto positive = CLI::Range(1, std::numeric_limits<int>::max());

  LearnerOptions lo;
  CLI::App* learner = app.add_subcommand("learner", "MT-SAC updates/s beside the GEMM peak");
  learner->add_option("--batch", lo.batch, "batch size")->check(positive)->capture_default_str();
  learner->add_option("--hidden", lo.hidden, "hidden width")
      ->check(positive)
      ->capture_default_str();
  learner->add_option("--layers", lo.layers, "hidden layers")
      ->check(positive)
      ->capture_default_str();
  learner->add_option("--tasks", lo.tasks, "tasks")->check(positive)->capture_default_str();
  learner->add_option("--threads", lo.threads, "threads of the update (learner.threads)")
      ->check(CLI::Range(1, 2))
      ->capture_default_str();
  learner->add_option("--updates", lo.updates, "timed updates")
      ->check(positive)
      ->capture_default_str();
  learner->add_option("--warmup", lo.warmup, "untimed updates first")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  learner->add_option("--embedding", lo.embedding, "task embedding")
      ->check(CLI::IsMember({"SINE", "ONE_HOT", "LEARNED"}))
      ->capture_default_str();
  learner->add_flag("--v1", lo.v1, "the seed's SAC v1 (a value network)");
  learner
      ->add_option("--gemm", lo.gemm,
                   "products on: auto (the fastest fp32 here), or one (onednn-bf16: bf16)")
      ->check(CLI::IsMember({"auto", "eigen", "openblas", "blis", "onednn-bf16"}))
      ->capture_default_str();
  learner->add_flag("--json", lo.json, "one JSON object");

  mtq::bench::LatencyOptions lat;
  CLI::App* latency = app.add_subcommand("dds-latency", "policy broadcast latency to N sinks");
  latency->add_option("--actors", lat.actors, "sink counts, one run each (1..64)")
      ->delimiter(',')
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  latency->add_option("--samples", lat.samples, "versions timed")
      ->check(positive)
      ->capture_default_str();
  latency->add_option("--warmup", lat.warmup, "versions not counted")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  latency->add_option("--period-ms", lat.period_ms, "between versions")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  latency->add_option("--domain", lat.domain, "DDS domain id")->capture_default_str();
  latency->add_option("--security", lat.security,
                      "DDS Security folder (launch/mtq security init DIR bench:0)");
  latency->add_option("--spawn-prefix", lat.spawn_prefix,
                      "before each sink's command line (another host's namespaces)");
  latency->add_flag("--json", lat.json, "one JSON object per run");

  mtq::bench::SinkOptions sink;
  CLI::App* sink_cmd = app.add_subcommand("dds-sink", "");  // spawned by dds-latency; hidden
  sink_cmd->add_option("--domain", sink.domain, "DDS domain id");
  sink_cmd->add_option("--id", sink.id, "sink id");
  sink_cmd->add_option("--security", sink.security, "DDS Security folder");

  mtq::bench::ThroughputOptions tp;
  CLI::App* throughput =
      app.add_subcommand("dds-throughput", "transitions/s into a real mtq-replay");
  throughput->add_option("--seconds", tp.seconds, "per mode")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  throughput->add_option("--batch", tp.batch, "transitions per message")
      ->check(positive)
      ->capture_default_str();
  throughput->add_option("--persist", tp.persist, "the replay's WAL on, off, or both in turn")
      ->delimiter(',')
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  throughput->add_option("--domain", tp.domain, "first DDS domain id")->capture_default_str();
  throughput->add_option("--replay-bin", tp.replay_bin, "mtq-replay (default: beside mtq-bench)");
  throughput->add_option("--run-root", tp.run_root, "where run folders go (default: runs/)");
  throughput->add_option("--security", tp.security,
                         "DDS Security folder (launch/mtq security init DIR bench:0 replay:0)");
  throughput->add_option("--spawn-prefix", tp.spawn_prefix,
                         "before the replay's command line (another host's namespaces)");
  throughput->add_flag("--json", tp.json, "one JSON object per mode");

  mtq::bench::DriftOptions drift;
  CLI::App* drift_cmd =
      app.add_subcommand("drift", "bf16 against fp32: parameters and losses after N updates");
  drift_cmd->add_option("--batch", drift.batch, "batch size")
      ->check(positive)
      ->capture_default_str();
  drift_cmd->add_option("--at", drift.at, "compare after these many updates")
      ->delimiter(',')
      ->check(positive)
      ->capture_default_str();
  drift_cmd->add_flag("--json", drift.json, "one JSON object per comparison");

  if (const auto exit_code = mtq::ParseCommandLine(&app, argc, argv)) return *exit_code;
  if (learner->parsed()) return Learner(lo, cmdline);
  if (drift_cmd->parsed()) return mtq::bench::Drift(drift, cmdline);
  if (latency->parsed()) return mtq::bench::DdsLatency(lat, cmdline);
  if (sink_cmd->parsed()) return mtq::bench::DdsSink(sink);
  return mtq::bench::DdsThroughput(tp, cmdline);
}
