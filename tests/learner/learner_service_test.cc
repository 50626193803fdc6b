// The learner service driven in-process, its batches from memory instead of
// the replay server (its DDS participant is real: policy weights and status
// go out on a test domain): it trains to max_updates, publishes rising
// policy versions, checkpoints, writes metrics, resumes from its checkpoint
// past every version it published, and warm-starts on the demo table.
#include "learner/learner_service.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "core/dds.h"
#include "core/nn/gemm.h"
#include "core/nn/random.h"
#include "rl/checkpointer.h"
#include "tests/common/batches.h"
#include "tests/common/in_process.h"

namespace mtq::learner {
namespace {

namespace fs = std::filesystem;
using testing::ContextFromText;
using testing::MemoryBatchSource;

// learner_fields: more fields of the learner section; extra: other sections.
std::string LearnerConfig(uint64_t max_updates, const std::string& learner_fields = "",
                          const std::string& extra = "") {
  return "run_id: \"learner-in-process\"\nseed: 3\ndds { domain_id: " +
         std::to_string(testing::InProcessDomain()) +
         " }\n"
         "sac { hidden: 32 layers: 2 batch_size: 32 num_tasks: 2 }\n"
         "learner { max_updates: " +
         std::to_string(max_updates) + " publish_every_updates: 10 checkpoint_every_updates: 100 " +
         learner_fields + " }\n" + extra;
}

// Random transitions of tasks 0 and 1; each batch its own draws.
MemoryBatchSource::Maker RandomBatches() {
  auto rng = std::make_shared<std::mt19937_64>(11);
  return [rng](const std::string&, uint32_t) {
    Batch b;
    b.Resize(32);
    nn::FillNormal(*rng, b.obs.data(), b.obs.size());
    nn::FillNormal(*rng, b.next_obs.data(), b.next_obs.size());
    for (float& a : b.action) a = 2.f * nn::Uniform01(*rng) - 1.f;
    for (int i = 0; i < b.size; ++i) {
      b.reward[i] = static_cast<float>(i % 4) * 0.25f;
      b.terminal[i] = 0;
      b.task[i] = i % 2;
    }
    return b;
  };
}

// Policy versions seen on mtq/policy.
class PolicyWatcher {
 public:
  explicit PolicyWatcher(dds::Participant& p)
      : reader_(p, dds::kPolicyTopic, "policy_reader",
                [this](wire::Weights& w, const dds::fdds::SampleInfo&) {
                  std::lock_guard<std::mutex> lock(mu_);
                  versions_.push_back(w.version());
                }) {}
  std::vector<uint64_t> versions() {
    std::lock_guard<std::mutex> lock(mu_);
    return versions_;
  }

 private:
  std::mutex mu_;
  std::vector<uint64_t> versions_;
  dds::Reader<wire::WeightsPubSubType> reader_;
};

// Runs `service` on a thread until `done()` or 60 s, then stops it.
template <typename Done>
bool RunUntil(LearnerService* service, Done done) {
  int rc = -1;
  std::thread t([&] { rc = service->Run(); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool met = false;
  while (!(met = done()) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  service->Stop();
  t.join();
  EXPECT_EQ(rc, 0);
  return met;
}

uint64_t LatestCheckpointStep(const std::string& run_dir) {
  rl::Checkpointer c((fs::path(run_dir) / "checkpoints").string(), 3);
  std::string path;
  const auto ckpt = c.LoadLatest(&path);
  return ckpt ? ckpt->update_step() : 0;
}

TEST(LearnerServiceTest, TrainsPublishesCheckpointsAndResumesPastItsVersions) {
  testing::TempDir dir;
  ProcessContext ctx = ContextFromText("learner", LearnerConfig(200), dir.path());
  dds::Participant watcher_participant(ctx.config().dds());
  PolicyWatcher watcher(watcher_participant);

  const auto newest = [&] {
    const auto v = watcher.versions();
    return v.empty() ? uint64_t{0} : v.back();
  };
  auto* source = new MemoryBatchSource(RandomBatches());
  std::vector<uint64_t> first_versions;
  {
    LearnerService learner(ctx, std::unique_ptr<BatchSource>(source));
    // Stopped once the checkpoint is written and the last version has
    // arrived (a writer gone before the watcher matched it delivers nothing).
    ASSERT_TRUE(RunUntil(&learner,
                         [&] { return LatestCheckpointStep(dir.path()) == 200 && newest() == 22; }))
        << "checkpoint at " << LatestCheckpointStep(dir.path()) << ", newest version " << newest();
    EXPECT_EQ(source->received(), 200u) << "one batch per update, none after max_updates";
    for (const auto& d : source->draws()) EXPECT_EQ(d.table, "online");
  }
  // One publish at the start, one every 10 updates, one at max_updates: the
  // newest version is 22 (mtq/policy keeps only the newest sample, so the
  // reader may miss some in between).
  first_versions = watcher.versions();
  // Metrics every 100 updates.
  std::ifstream metrics(fs::path(dir.path()) / "metrics" / "learner-0.jsonl");
  std::set<uint64_t> metric_steps;
  for (std::string line; std::getline(metrics, line);) {
    metric_steps.insert(ParseJson(line).at("update_step").get<uint64_t>());
  }
  EXPECT_EQ(metric_steps, (std::set<uint64_t>{100, 200}));

  // The next leg: resumes at 200 and goes on to 300; its first version is
  // above every version the first leg may have published after its checkpoint.
  ProcessContext next = ContextFromText("learner", LearnerConfig(300), dir.path());
  auto* source2 = new MemoryBatchSource(RandomBatches());
  const size_t seen_before = watcher.versions().size();
  {
    LearnerService learner(next, std::unique_ptr<BatchSource>(source2));
    ASSERT_TRUE(RunUntil(&learner,
                         [&] { return LatestCheckpointStep(dir.path()) == 300 && newest() == 46; }))
        << "checkpoint at " << LatestCheckpointStep(dir.path()) << ", newest version " << newest();
    EXPECT_EQ(source2->received(), 100u) << "resumed at 200, not at 0";
  }
  // Resumed with version 22 + 100 / 10 + 2 = 34 (the versions the killed
  // leg may have published after its checkpoint are skipped): 35 first,
  // then 10 more, then the last at max_updates: 46 (waited for above).
  const auto all = watcher.versions();
  ASSERT_GT(all.size(), seen_before) << "newest " << newest();
  EXPECT_GE(all[seen_before], 35u);
  for (size_t i = 1; i < all.size(); ++i) EXPECT_GT(all[i], all[i - 1]) << i;
}

// A batch whose finite values overflow the critic (a reward of 3e38 passes a
// NaN check): the update is rolled back to the newest checkpoint, every
// checkpoint written stays finite, and the learner goes on to max_updates.
// The control: the same run without the batch rolls nothing back.
TEST(LearnerServiceTest, AnUpdateThatGoesNonFiniteIsRolledBackAndNeverCheckpointed) {
  for (const bool poisoned : {false, true}) {
    SCOPED_TRACE(poisoned ? "poisoned" : "control");
    testing::TempDir dir;
    ProcessContext ctx = ContextFromText("learner", LearnerConfig(300), dir.path());
    auto draws = std::make_shared<int>(0);
    auto maker = [good = RandomBatches(), draws, poisoned](const std::string& t, uint32_t n) {
      Batch b = good(t, n);
      if (poisoned && ++*draws == 151) b.reward[3] = 3e38f;
      return b;
    };
    auto* source = new MemoryBatchSource(maker);
    LearnerService learner(ctx, std::unique_ptr<BatchSource>(source));
    ASSERT_TRUE(RunUntil(&learner, [&] { return LatestCheckpointStep(dir.path()) == 300; }));
    EXPECT_EQ(learner.rollbacks(), poisoned ? 1u : 0u);
    // Updates 101-151 were undone (back to the checkpoint at 100) and redone.
    EXPECT_EQ(source->received(), poisoned ? 351u : 300u);
    rl::Checkpointer c((fs::path(dir.path()) / "checkpoints").string(), 3);
    for (const std::string& f : c.List()) EXPECT_NO_THROW(rl::Checkpointer::Read(f)) << f;
  }
}

TEST(LearnerServiceTest, WarmStartDrawsDemosThenTheSampleTableWithTheDemoShare) {
  testing::TempDir dir;
  ProcessContext ctx = ContextFromText(
      "learner",
      LearnerConfig(80, "bc_warmstart_updates: 30 demo_share: 0.5 sample_table: \"mixed\"",
                    "replay { demo_episodes_per_task: 1 }\n"),
      dir.path());
  auto* source = new MemoryBatchSource(RandomBatches());
  LearnerService learner(ctx, std::unique_ptr<BatchSource>(source));
  ASSERT_TRUE(RunUntil(&learner, [&] { return LatestCheckpointStep(dir.path()) == 80; }));
  const auto draws = source->draws();
  ASSERT_EQ(draws.size(), 80u);
  for (size_t i = 0; i < draws.size(); ++i) {
    if (i < 30) {
      EXPECT_EQ(draws[i].table, "demo") << i;
      EXPECT_EQ(draws[i].demo_count, 32u) << i;
    } else {
      EXPECT_EQ(draws[i].table, "mixed") << i;
      EXPECT_EQ(draws[i].demo_count, 16u) << i;
    }
  }
}

// learner.gemm bf16-where-available: oneDNN bf16 where it runs (this CPU has
// AVX512_BF16 or not), else Eigen; onednn-bf16 named outright where it cannot
// run is a config error, bf16-where-available never is.
TEST(LearnerServiceTest, Bf16WhereAvailableTakesBf16OnlyWhereItRuns) {
  testing::TempDir dir;
  const bool bf16 = nn::GemmAvailable(nn::GemmBackend::kOneDnnBf16);
  {
    ProcessContext ctx =
        ContextFromText("learner", LearnerConfig(10, "gemm: \"bf16-where-available\""), dir.path());
    LearnerService learner(ctx, std::make_unique<MemoryBatchSource>(RandomBatches()));
    EXPECT_EQ(nn::CurrentGemmBackend(),
              bf16 ? nn::GemmBackend::kOneDnnBf16 : nn::GemmBackend::kEigen);
  }
  nn::SetGemmBackend(nn::GemmBackend::kEigen);
  testing::TempDir other;
  ProcessContext named =
      ContextFromText("learner", LearnerConfig(10, "gemm: \"onednn-bf16\""), other.path());
  if (bf16) {  // the control of the fallback: named, it runs
    LearnerService learner(named, std::make_unique<MemoryBatchSource>(RandomBatches()));
    EXPECT_EQ(nn::CurrentGemmBackend(), nn::GemmBackend::kOneDnnBf16);
  } else {
    EXPECT_THROW(LearnerService(named, std::make_unique<MemoryBatchSource>(RandomBatches())),
                 ConfigError);
  }
  nn::SetGemmBackend(nn::GemmBackend::kEigen);
}

TEST(LearnerServiceTest, DemosAskedForWithoutADemoTableIsAConfigError) {
  testing::TempDir dir;
  ProcessContext ctx = ContextFromText("learner", LearnerConfig(10, "demo_share: 0.5"), dir.path());
  try {
    LearnerService learner(ctx, std::make_unique<MemoryBatchSource>(RandomBatches()));
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.demo_share"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mtq::learner
