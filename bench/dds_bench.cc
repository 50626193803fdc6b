// mtq-bench dds-*: transport benchmarks over the real Fast DDS profiles
// (deploy/dds_profiles.xml), on one host, each on its own domain id.
//
//   mtq-bench dds-latency --actors 1,2,4 [--samples 200] [--period-ms 50] [--domain D] [--json]
//     policy broadcast latency of the real MT-SAC actor weights (hidden 256 x 2,
//     7 tasks) from one policy_writer to N `mtq-bench dds-sink` processes
//     (policy_reader), each acking every version on a small reply topic with its
//     CLOCK_REALTIME receive time (listener callback) and the time its Policy is
//     rebuilt (UnpackWeights + CRC + Policy::FromParams).
//   mtq-bench dds-throughput [--seconds 10] [--persist on,off] [--batch 50] [--domain D] [--json]
//     transitions/s from one actor-like transitions_writer to a real mtq-replay
//     process (samples_per_insert 0: no rate limiter), counted by the replay's
//     own `inserts` status counter.
#include "bench/dds_bench.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "core/batch.h"
#include "core/config.h"
#include "core/dds.h"
#include "core/json.h"
#include "core/wire_codec.h"
#include "rl/sac.h"
#include "tools/status_monitor.h"

namespace mtq::bench {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr const char* kAckTopic = "mtq/bench/policy_ack";
constexpr const char* kRunId = "mtq-bench";

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

std::string SelfExe() { return fs::read_symlink("/proc/self/exe").string(); }

// Prepended to every child's command line (--spawn-prefix): another host's
// namespaces, e.g. "tests/network/hosts.sh exec NAME b", which execs in place.
std::vector<std::string> g_spawn_prefix;

void SetSpawnPrefix(const std::string& prefix) {
  std::istringstream words(prefix);
  g_spawn_prefix.clear();
  for (std::string w; words >> w;) g_spawn_prefix.push_back(w);
}

// Starts argv[0] with argv; the child gets SIGTERM when the bench dies.
pid_t Spawn(std::vector<std::string> args, const std::string& log_path = "") {
  args.insert(args.begin(), g_spawn_prefix.begin(), g_spawn_prefix.end());
  const pid_t parent = ::getpid();
  std::fflush(nullptr);  // or the child's freopen writes our buffered output again
  const pid_t pid = ::fork();
  if (pid < 0) {
    std::perror("fork");
    std::exit(1);
  }
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(1);
    if (!log_path.empty()) {
      if (std::freopen(log_path.c_str(), "w", stdout) == nullptr) ::_exit(1);
      ::dup2(::fileno(stdout), 2);
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    std::perror("execvp");
    ::_exit(127);
  }
  return pid;
}

int StopChild(pid_t pid) {
  ::kill(pid, SIGTERM);
  int st = 0;
  for (int i = 0; i < 200; ++i) {  // up to 10 s for a clean shutdown
    if (::waitpid(pid, &st, WNOHANG) == pid) return st;
    std::this_thread::sleep_for(50ms);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &st, 0);
  return st;
}

double Pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double idx = p / 100.0 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(idx), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (idx - static_cast<double>(lo));
}

// `security`: a folder of `launch/mtq security init` whose "bench-0" identity
// every bench participant uses ("" = no DDS Security).
config::DdsConfig DdsOn(uint32_t domain, const std::string& security) {
  config::DdsConfig c;
  c.set_domain_id(domain);
  if (!security.empty()) {
    c.mutable_security()->set_enabled(true);
    c.mutable_security()->set_dir(security);
    c.mutable_security()->set_identity("bench-0");
  }
  return c;
}

// A numeric field of a JSON object (false if absent or not a number).
template <typename T>
bool JsonField(const std::string& json, const char* key, T* out) {
  const Json j = ParseJson(json);
  if (!j.is_object() || !j.contains(key)) return false;
  if (std::is_same_v<T, bool> ? !j[key].is_boolean() : !j[key].is_number()) return false;
  *out = j[key].get<T>();
  return true;
}

mtq::nn::NetParams RealPolicyParams() {
  config::SacConfig cfg;
  cfg.set_hidden(256);
  cfg.set_layers(2);
  cfg.set_num_tasks(7);
  cfg.set_batch_size(256);
  mtq::rl::MtSac sac(cfg, 1);
  return sac.ExportPolicy();
}

// ---------------------------------------------------------------- latency

struct Ack {
  uint32_t sink = 0;
  uint64_t version = 0, stamp = 0, recv = 0, ready = 0;
  bool ok = false;
};

struct LatencyResult {
  int actors = 0;
  int versions = 0;
  size_t acks = 0, expected = 0;
  std::vector<double> transport_ms, e2e_ms;
};

LatencyResult LatencyRun(int actors, int samples, int warmup, int period_ms, uint32_t domain,
                         const std::string& security, const mtq::nn::NetParams& params,
                         std::vector<double>* pack_ms, std::vector<double>* write_ms) {
  LatencyResult res;
  res.actors = actors;
  dds::Participant p(DdsOn(domain, security));
  dds::Identity who{kRunId, "learner", 0};
  std::mutex mu;
  std::condition_variable cv;
  std::map<uint64_t, std::vector<Ack>> acks;  // guarded by mu
  dds::Reader<wire::MetricPubSubType> ack_reader(
      p, kAckTopic, "metrics_reader", [&](wire::Metric& m, const dds::fdds::SampleInfo&) {
        Ack a;
        a.sink = m.header().sender_id();
        a.version = m.header().policy_version();
        JsonField(m.json(), "stamp", &a.stamp);
        JsonField(m.json(), "recv", &a.recv);
        JsonField(m.json(), "ready", &a.ready);
        JsonField(m.json(), "ok", &a.ok);
        {
          std::lock_guard<std::mutex> lock(mu);
          acks[a.version].push_back(a);
        }
        cv.notify_all();
      });
  dds::Writer<wire::WeightsPubSubType> writer(p, dds::kPolicyTopic, "policy_writer");

  std::vector<pid_t> sinks;
  const std::string self = SelfExe();
  for (int i = 0; i < actors; ++i) {
    sinks.push_back(Spawn({self, "dds-sink", "--domain", std::to_string(domain), "--id",
                           std::to_string(i), "--security", security}));
  }
  const bool matched = writer.WaitForMatch(actors, 60s) && ack_reader.WaitForMatch(actors, 60s);
  if (!matched) {
    std::fprintf(stderr, "dds-latency: only %d/%d sinks matched in 60 s\n", writer.matched(),
                 actors);
    for (pid_t s : sinks) StopChild(s);
    std::exit(1);
  }
  wire::Weights w;
  const int total = warmup + samples;
  for (int v = 1; v <= total; ++v) {
    const auto t_start = Clock::now();
    const auto tp0 = Clock::now();
    PackWeights(params, "actor", static_cast<uint64_t>(v), &w);
    const auto tp1 = Clock::now();
    dds::FillHeader(who, static_cast<uint64_t>(v), static_cast<uint64_t>(v), &w.header());
    writer.Write(w);
    const auto tp2 = Clock::now();
    if (v > warmup) {
      pack_ms->push_back(std::chrono::duration<double, std::milli>(tp1 - tp0).count());
      write_ms->push_back(std::chrono::duration<double, std::milli>(tp2 - tp1).count());
    }
    {
      // Next version once every sink has this one (or after 2 s): the figure
      // is the latency of one broadcast, not of a queue of them.
      std::unique_lock<std::mutex> lock(mu);
      cv.wait_for(lock, 2s, [&] { return static_cast<int>(acks[v].size()) >= actors; });
    }
    std::this_thread::sleep_until(t_start + std::chrono::milliseconds(period_ms));
  }
  {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait_for(lock, 2s, [&] { return static_cast<int>(acks[total].size()) >= actors; });
    for (const auto& [v, list] : acks) {
      if (static_cast<int>(v) <= warmup) continue;
      for (const Ack& a : list) {
        ++res.acks;
        if (!a.ok || a.recv < a.stamp) continue;
        res.transport_ms.push_back(static_cast<double>(a.recv - a.stamp) / 1e6);
        res.e2e_ms.push_back(static_cast<double>(a.ready - a.stamp) / 1e6);
      }
    }
  }
  res.versions = samples;
  res.expected = static_cast<size_t>(samples) * static_cast<size_t>(actors);
  for (pid_t s : sinks) StopChild(s);
  return res;
}

}  // namespace

uint32_t DefaultDomain() { return 150 + static_cast<uint32_t>(::getpid() % 70); }

int DdsSink(const SinkOptions& o) {
  const uint32_t domain = o.domain, id = o.id;
  ::signal(SIGTERM, OnSignal);
  ::signal(SIGINT, OnSignal);
  dds::Participant p(DdsOn(domain, o.security));
  dds::Identity who{kRunId, "actor", id};
  dds::Writer<wire::MetricPubSubType> ack(p, kAckTopic, "metrics_writer");
  if (!ack.WaitForMatch(1, 60s)) return 3;
  uint64_t seq = 0;
  mtq::rl::Policy policy;
  wire::Metric m;
  dds::Reader<wire::WeightsPubSubType> reader(
      p, dds::kPolicyTopic, "policy_reader", [&](wire::Weights& w, const dds::fdds::SampleInfo&) {
        const uint64_t recv = dds::NowNs();
        mtq::nn::NetParams params;
        std::string kind;
        bool ok = UnpackWeights(w, &params, &kind);
        if (ok) {
          try {
            policy = mtq::rl::Policy::FromParams(params);
          } catch (const std::exception&) {
            ok = false;
          }
        }
        const uint64_t ready = dds::NowNs();
        dds::FillHeader(who, ++seq, w.version(), &m.header());
        m.name("policy_ack");
        m.json(JsonText(Json{{"stamp", w.header().stamp_ns()},
                             {"recv", recv},
                             {"ready", ready},
                             {"bytes", w.payload().size()},
                             {"ok", ok}}));
        ack.Write(m);
      });
  while (!g_stop) std::this_thread::sleep_for(20ms);
  return 0;
}

int DdsLatency(const LatencyOptions& o, const std::string& cmdline) {
  SetSpawnPrefix(o.spawn_prefix);
  const std::vector<int>& actor_counts = o.actors;
  const int samples = o.samples, warmup = o.warmup, period_ms = o.period_ms;
  uint32_t domain = o.domain;

  const mtq::nn::NetParams params = RealPolicyParams();
  const size_t bytes = params.ByteSizeLong();
  const bool json = o.json;
  if (!json) {
    std::printf("command: %s\n", cmdline.c_str());
    std::printf(
        "policy: MT-SAC actor hidden 256x2, 7 tasks, NetParams %zu bytes; one version "
        "every %d ms, next only after all acks; %d warm-up versions not counted; DDS Security "
        "%s\n",
        bytes, period_ms, warmup, o.security.empty() ? "off" : o.security.c_str());
    std::printf(
        "| actors | versions | acks | transport p50 ms | p99 ms | max ms | "
        "+unpack p50 ms | p99 ms | pack p50 ms | write() p50 ms |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  }
  for (int n : actor_counts) {
    std::vector<double> pack_ms, write_ms;
    const LatencyResult r = LatencyRun(n, samples, warmup, period_ms, domain++, o.security, params,
                                       &pack_ms, &write_ms);
    if (json) {
      std::printf(
          "{\"bench\": \"dds-latency\", \"security\": %s, \"actors\": %d, \"bytes\": %zu, "
          "\"versions\": %d, "
          "\"acks\": %zu, \"expected\": %zu, \"transport_ms\": {\"p50\": %.3f, \"p99\": %.3f, "
          "\"max\": %.3f}, \"with_unpack_ms\": {\"p50\": %.3f, \"p99\": %.3f, \"max\": %.3f}, "
          "\"pack_ms_p50\": %.3f, \"write_ms_p50\": %.3f, \"cmd\": \"%s\"}\n",
          o.security.empty() ? "false" : "true", n, bytes, r.versions, r.acks, r.expected,
          Pct(r.transport_ms, 50), Pct(r.transport_ms, 99), Pct(r.transport_ms, 100),
          Pct(r.e2e_ms, 50), Pct(r.e2e_ms, 99), Pct(r.e2e_ms, 100), Pct(pack_ms, 50),
          Pct(write_ms, 50), cmdline.c_str());
    } else {
      std::printf("| %d | %d | %zu/%zu | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", n,
                  r.versions, r.acks, r.expected, Pct(r.transport_ms, 50), Pct(r.transport_ms, 99),
                  Pct(r.transport_ms, 100), Pct(r.e2e_ms, 50), Pct(r.e2e_ms, 99), Pct(pack_ms, 50),
                  Pct(write_ms, 50));
    }
    std::fflush(stdout);
  }
  return 0;
}

// ------------------------------------------------------------- throughput

namespace {

struct StatusPoint {
  double inserts = 0;
  uint64_t stamp_ns = 0;
  uint64_t seq = 0;
};

bool ReplayStatus(const tools::StatusMonitor& mon, StatusPoint* out, std::string* state) {
  for (const auto& s : mon.Snapshot()) {
    if (s.role != "replay") continue;
    if (state) *state = s.state;
    out->stamp_ns = s.stamp_ns;
    out->seq = s.seq;
    return JsonField(s.counters_json, "inserts", &out->inserts);
  }
  return false;
}

// Waits for a status of the replay newer than `after_seq`.
bool NextStatus(const tools::StatusMonitor& mon, uint64_t after_seq, StatusPoint* out,
                std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (ReplayStatus(mon, out, nullptr) && out->seq > after_seq) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

struct ThroughputResult {
  bool persist = false;
  double seconds = 0, inserts_per_s = 0, written_per_s = 0;
  uint64_t written = 0, inserted_total = 0;
  uint64_t write_failures = 0;
};

ThroughputResult ThroughputRun(bool persist, double seconds, int batch_n, uint32_t domain,
                               const std::string& security, const std::string& replay_bin,
                               const std::string& run_root) {
  ThroughputResult res;
  res.persist = persist;
  const std::string run_dir = run_root + "/dds-throughput-" + (persist ? "persist" : "nopersist") +
                              "-" + std::to_string(::getpid());
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  const std::string cfg_path = run_dir + "/config.pbtxt";
  {
    std::ofstream f(cfg_path);
    f << "run_id: \"" << kRunId << "\"\nseed: 1\n"
      << "dds { domain_id: " << domain
      << (security.empty() ? std::string()
                           : " security { enabled: true dir: \"" + security + "\" }")
      << " }\n"
      << "cluster { process { role: \"replay\" id: 0 } }\n"
      << "sac { num_tasks: 7 }\n"
      << "replay {\n  capacity_per_task: 100000\n  min_size_to_sample: 1\n"
      << "  samples_per_insert: 0\n  persist: " << (persist ? "true" : "false") << "\n}\n";
  }
  dds::Participant p(DdsOn(domain, security));
  tools::StatusMonitor mon(p, kRunId);
  const pid_t replay = Spawn({replay_bin, "--config", cfg_path, "--run-dir", run_dir, "--id", "0"},
                             run_dir + "/replay.log");
  {
    std::string state;
    StatusPoint sp;
    const auto deadline = Clock::now() + 60s;
    while (!(ReplayStatus(mon, &sp, &state) && state == "ready")) {
      int st = 0;
      if (::waitpid(replay, &st, WNOHANG) == replay || Clock::now() > deadline) {
        std::fprintf(stderr, "dds-throughput: mtq-replay did not get ready (log: %s/replay.log)\n",
                     run_dir.c_str());
        std::exit(1);
      }
      std::this_thread::sleep_for(20ms);
    }
  }
  dds::Writer<wire::TransitionBatchPubSubType> writer(p, dds::kTransitionsTopic,
                                                      "transitions_writer");
  if (!writer.WaitForMatch(1, 30s)) {
    std::fprintf(stderr, "dds-throughput: replay's transitions reader did not match\n");
    StopChild(replay);
    std::exit(1);
  }
  // A batch of plausible transitions (finite, tasks 0..6), converted once.
  Batch b;
  b.Resize(batch_n);
  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  for (float& x : b.obs) x = nd(rng);
  for (float& x : b.next_obs) x = nd(rng);
  for (float& x : b.action) x = std::clamp(nd(rng), -1.f, 1.f);
  for (int i = 0; i < batch_n; ++i) {
    b.reward[i] = nd(rng);
    b.terminal[i] = 0;
    b.task[i] = i % 7;
  }
  wire::TransitionBatch w;
  BatchToWire(b, 1, &w);
  dds::Identity who{kRunId, "actor", 0};
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> written{0}, failures{0};
  std::thread pub([&] {
    uint64_t seq = 0, first = 1;
    while (!stop) {
      w.first_transition_seq(first);
      dds::FillHeader(who, ++seq, 1, &w.header());
      if (writer.Write(w)) {
        first += static_cast<uint64_t>(batch_n);
        written += static_cast<uint64_t>(batch_n);
      } else {
        ++failures;  // blocked longer than max_blocking_time: retry the same batch
        --seq;
      }
    }
  });
  // One status period of warm-up, then inserts between two replay statuses.
  StatusPoint s0, s1, s2;
  NextStatus(mon, 0, &s0, 5s);
  NextStatus(mon, s0.seq, &s1, 5s);
  const uint64_t w1 = written.load();
  const auto t1 = Clock::now();
  std::this_thread::sleep_until(t1 + std::chrono::duration<double>(seconds));
  NextStatus(mon, s1.seq, &s2, 5s);
  const uint64_t w2 = written.load();
  const auto t2 = Clock::now();
  stop = true;
  pub.join();
  res.seconds = static_cast<double>(s2.stamp_ns - s1.stamp_ns) / 1e9;
  res.inserts_per_s = (s2.inserts - s1.inserts) / res.seconds;
  res.written_per_s = static_cast<double>(w2 - w1) / std::chrono::duration<double>(t2 - t1).count();
  res.written = written.load();
  res.write_failures = failures.load();
  // Everything written reaches the store (RELIABLE): wait for the last inserts.
  StatusPoint last = s2;
  const auto deadline = Clock::now() + 10s;
  while (last.inserts < static_cast<double>(res.written) && Clock::now() < deadline) {
    NextStatus(mon, last.seq, &last, 2s);
  }
  res.inserted_total = static_cast<uint64_t>(last.inserts);
  StopChild(replay);
  fs::remove_all(run_dir);
  return res;
}

}  // namespace

int DdsThroughput(const ThroughputOptions& o, const std::string& cmdline) {
  SetSpawnPrefix(o.spawn_prefix);
  const double seconds = o.seconds;
  const int batch_n = o.batch;
  uint32_t domain = o.domain;
  const std::string replay_bin = o.replay_bin.empty()
                                     ? (fs::path(SelfExe()).parent_path() / "mtq-replay").string()
                                     : o.replay_bin;
  const std::string run_root = o.run_root.empty() ? ResolveRepoPath("runs") : o.run_root;
  std::vector<bool> modes;
  for (const std::string& m : o.persist) modes.push_back(m == "on");
  const bool json = o.json;
  if (!json) {
    std::printf("command: %s\n", cmdline.c_str());
    std::printf(
        "one transitions_writer, %d-transition batches, to %s (samples_per_insert 0), "
        "%.0f s per mode, counted by the replay's `inserts` status; DDS Security %s\n",
        batch_n, replay_bin.c_str(), seconds, o.security.empty() ? "off" : o.security.c_str());
    std::printf(
        "| persist | transitions/s inserted | transitions/s written | batches/s | "
        "written | inserted (end) | blocked writes |\n|---|---|---|---|---|---|---|\n");
  }
  for (bool persist : modes) {
    const ThroughputResult r =
        ThroughputRun(persist, seconds, batch_n, domain++, o.security, replay_bin, run_root);
    if (json) {
      std::printf(
          "{\"bench\": \"dds-throughput\", \"security\": %s, \"persist\": %s, \"batch\": %d, "
          "\"seconds\": "
          "%.3f, \"transitions_per_s\": %.0f, \"written_per_s\": %.0f, \"written\": %llu, "
          "\"inserted\": %llu, \"blocked_writes\": %llu, \"cmd\": \"%s\"}\n",
          o.security.empty() ? "false" : "true", persist ? "true" : "false", batch_n, r.seconds,
          r.inserts_per_s, r.written_per_s, static_cast<unsigned long long>(r.written),
          static_cast<unsigned long long>(r.inserted_total),
          static_cast<unsigned long long>(r.write_failures), cmdline.c_str());
    } else {
      std::printf("| %s | %.0f | %.0f | %.0f | %llu | %llu | %llu |\n", persist ? "on" : "off",
                  r.inserts_per_s, r.written_per_s, r.inserts_per_s / batch_n,
                  static_cast<unsigned long long>(r.written),
                  static_cast<unsigned long long>(r.inserted_total),
                  static_cast<unsigned long long>(r.write_failures));
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace mtq::bench
