// The single-life protocol: the plan's order and shards, the hard-life file,
// rows of several shard files, the setup check, the reward scale of a life,
// and a real screen and its lives through mtq-single-life with the shipped
// prior (frozen and fine-tune lives short enough to stay in seconds).
#include "single_life/protocol.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "core/json.h"
#include "core/nn/gemm.h"
#include "rl/sac.h"
#include "single_life/life.h"
#include "storage/life_result.h"
#include "tests/common/subprocess.h"

namespace fs = std::filesystem;
namespace sl = mtq::single_life;
using SL = mtq::config::SingleLifeConfig;

namespace {

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Row(const std::string& task, SL::Method m, uint64_t seed, bool success,
                const std::string& prior = "00c0ffee", uint64_t max_steps = 500) {
  mtq::storage::LifeResult r;
  r.task = task;
  r.method = m;
  r.seed = seed;
  r.success = success;
  r.steps = success ? 40 : max_steps;
  r.max_steps = max_steps;
  r.prior = prior;
  r.reward = mtq::storage::RewardName(m, true);
  return mtq::storage::ResultJson(r);
}

std::vector<std::string> Lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

}  // namespace

TEST(Protocol, TheGridIsTrialMajorAndShardsPartitionIt) {
  const auto lives = sl::GridLives({"push", "drawer-open", "window-close"}, 4, 1, {false, true});
  ASSERT_EQ(lives.size(), 24u);
  // Trial 0 of every task first: a protocol cut short has every task.
  EXPECT_EQ(lives[0].task, "push");
  EXPECT_EQ(lives[1].task, "drawer-open");
  EXPECT_EQ(lives[2].task, "window-close");
  EXPECT_EQ(lives[0].seed, 100000u);
  EXPECT_EQ(lives[3].seed, 100000u);
  EXPECT_TRUE(lives[3].mask_goal);
  EXPECT_EQ(lives[6].seed, 100001u);
  for (int n : {1, 2, 3, 5, 7, 30}) {
    std::multiset<std::string> seen;
    for (int i = 0; i < n; ++i)
      for (const auto& l : sl::ShardOf(lives, i, n))
        seen.insert(l.task + std::to_string(l.seed) + (l.mask_goal ? "on" : "off"));
    EXPECT_EQ(seen.size(), lives.size()) << n;
    for (const auto& k : seen) EXPECT_EQ(seen.count(k), 1u) << n << " " << k;
  }
  int i = -1, n = -1;
  EXPECT_TRUE(sl::ParseShard("1/4", &i, &n));
  EXPECT_EQ(i, 1);
  EXPECT_EQ(n, 4);
  for (const char* bad : {"4/4", "-1/4", "1/0", "1", "/4", "1/", "a/b", "1/4x", "1 /4"})
    EXPECT_FALSE(sl::ParseShard(bad, &i, &n)) << bad;
  EXPECT_EQ(sl::ResultFileName(0, 1), "lives.jsonl");
  EXPECT_EQ(sl::ResultFileName(2, 8), "lives-2-of-8.jsonl");
}

TEST(Protocol, RoundRobinAndFirstPerTaskKeepEachTasksOrder) {
  const std::vector<sl::LifeSpec> lives{{"a", 1}, {"a", 2}, {"a", 3}, {"b", 7}, {"c", 9}, {"c", 8}};
  const auto rr = sl::RoundRobin(lives);
  const std::vector<sl::LifeSpec> want{{"a", 1}, {"b", 7}, {"c", 9}, {"a", 2}, {"c", 8}, {"a", 3}};
  EXPECT_EQ(rr, want);
  const auto two = sl::FirstPerTask(rr, 2);
  const std::vector<sl::LifeSpec> want2{{"a", 1}, {"b", 7}, {"c", 9}, {"a", 2}, {"c", 8}};
  EXPECT_EQ(two, want2);
  EXPECT_EQ(sl::FirstPerTask(rr, 0), rr);
}

TEST(Protocol, RowsOfEveryShardFileCountAndTheFirstOfALifeWins) {
  const fs::path d = FreshDir("mtq_rows");
  const std::string a = Row("push", SL::MT_QWALE, 5, true);
  const std::string b = Row("push", SL::MT_QWALE, 5, false);  // the same life again
  const std::string c = Row("push", SL::MT_SAC_FINETUNE, 5, false);
  mtq::testing::WriteFile((d / "lives-0-of-2.jsonl").string(), a + "\n" + b + "\n");
  mtq::testing::WriteFile((d / "lives-1-of-2.jsonl").string(), c + "\n{\"task\": \"cut");
  mtq::testing::WriteFile((d / "other.jsonl").string(), Row("push", SL::MT_QWALE, 6, true) + "\n");
  const auto rows = sl::ReadResultRows(d);
  ASSERT_EQ(rows.size(), 2u);  // other.jsonl is not a rows file; the cut line is no row
  EXPECT_EQ(rows.at("push|mt-qwale|off|5"), a);
  EXPECT_EQ(rows.at("push|mt-sac-finetune|off|5"), c);
  EXPECT_TRUE(sl::ReadResultRows(d / "absent").empty());
}

TEST(Protocol, ARunFolderRefusesRowsOfAnotherSetupAndAcceptsItsOwn) {
  const fs::path d = FreshDir("mtq_setup");
  mtq::testing::WriteFile((d / "lives.jsonl").string(),
                          Row("push", SL::MT_QWALE, 5, true, "00c0ffee", 500) + "\n");
  const auto rows = sl::ReadResultRows(d);
  EXPECT_NO_THROW(sl::CheckRowsMatch(rows, {"00c0ffee", 500, 1.f}, d));
  const auto message = [&](const sl::RowSetup& s) {
    try {
      sl::CheckRowsMatch(rows, s, d);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message({"deadbeef", 500, 1.f}).find("prior 00c0ffee"), std::string::npos);
  EXPECT_NE(message({"00c0ffee", 100000, 1.f}).find("max_steps 500"), std::string::npos);
  EXPECT_NE(message({"00c0ffee", 500, 10.f}).find("reward_scale"), std::string::npos);
  // A row without a precision is fp32's.
  EXPECT_EQ(message({"00c0ffee", 500, 1.f, "bf16"}).find("(accepted)"), std::string::npos);
  EXPECT_NE(message({"00c0ffee", 500, 1.f, "bf16"}).find("precision fp32"), std::string::npos);
  // A row of the format before these fields: refused, not taken for this setup.
  mtq::testing::WriteFile((d / "lives.jsonl").string(),
                          "{\"task\":\"push\",\"method\":\"mt-qwale\",\"masking\":\"off\","
                          "\"seed\":5,\"success\":true,\"steps\":4}\n");
  EXPECT_THROW(sl::CheckRowsMatch(sl::ReadResultRows(d), {"00c0ffee", 500, 1.f}, d),
               std::runtime_error);
}

TEST(Protocol, TheHardLivesAreTheFrozenFailuresAndTheirFileRoundTrips) {
  const std::vector<sl::LifeSpec> candidates{
      {"push", 1}, {"push", 2}, {"drawer-open", 1}, {"drawer-open", 2}, {"push", 3}};
  std::map<std::string, std::string> rows;
  const std::set<std::pair<std::string, uint64_t>> fails{
      {"push", 2}, {"drawer-open", 1}, {"push", 3}};
  for (const auto& c : candidates)
    rows[mtq::storage::ResultKey(c.task, SL::MT_SAC_FROZEN, false, c.seed)] =
        Row(c.task, SL::MT_SAC_FROZEN, c.seed, !fails.count({c.task, c.seed}));
  const sl::HardLives h = sl::HardLivesFromRows(candidates, rows, "layout", {"00c0ffee", 500, 1});
  const std::vector<sl::LifeSpec> want{{"push", 2}, {"drawer-open", 1}, {"push", 3}};
  EXPECT_EQ(h.lives, want);
  EXPECT_EQ(h.screened.at("push"), 3);
  EXPECT_EQ(h.failed.at("push"), 2);
  EXPECT_EQ(h.failed.at("drawer-open"), 1);

  const fs::path d = FreshDir("mtq_hard");
  sl::WriteHardLives((d / "hard.jsonl").string(), h);
  const sl::HardLives back = sl::ReadHardLives((d / "hard.jsonl").string());
  EXPECT_EQ(back.lives, h.lives);
  EXPECT_EQ(back.prior, "00c0ffee");
  EXPECT_EQ(back.max_steps, 500u);
  EXPECT_EQ(back.screened, h.screened);
  EXPECT_EQ(back.failed, h.failed);

  // A candidate without its row is an unfinished screen, not a pass.
  rows.erase(mtq::storage::ResultKey("push", SL::MT_SAC_FROZEN, false, 3));
  EXPECT_THROW(sl::HardLivesFromRows(candidates, rows, "layout", {"00c0ffee", 500, 1}),
               std::runtime_error);

  // A bad line is named by file and line.
  std::string text = mtq::testing::ReadFile((d / "hard.jsonl").string());
  mtq::testing::WriteFile((d / "bad.jsonl").string(),
                          text + "{\"task\":\"push\",\"seed\":9,\"masking\":\"maybe\"}\n");
  try {
    sl::ReadHardLives((d / "bad.jsonl").string());
    ADD_FAILURE() << "a masking of 'maybe' was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.jsonl:5: masking"), std::string::npos) << e.what();
  }
  mtq::testing::WriteFile((d / "nohead.jsonl").string(), "{\"task\":\"push\",\"seed\":9}\n");
  EXPECT_THROW(sl::ReadHardLives((d / "nohead.jsonl").string()), std::runtime_error);
  // A blank line before the header is no header; a count of the wrong type is named.
  mtq::testing::WriteFile((d / "blank.jsonl").string(), "\n" + text);
  EXPECT_EQ(sl::ReadHardLives((d / "blank.jsonl").string()).lives, h.lives);
  std::string typed = text;
  typed.replace(typed.find("\"push\":3"), 8, "\"push\":\"3\"");
  mtq::testing::WriteFile((d / "typed.jsonl").string(), typed);
  try {
    sl::ReadHardLives((d / "typed.jsonl").string());
    ADD_FAILURE() << "a count of \"3\" was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("typed.jsonl:1: header: screened.push"), std::string::npos)
        << e.what();
  }
}

TEST(Protocol, OnlyLivesDrawFromTheLifeStream) {
  mtq::config::RunConfig cfg;
  EXPECT_EQ(sl::LifeTaskOptions(cfg).stream, mtq::tasks::LayoutStream::kLife);
  EXPECT_EQ(mtq::tasks::TaskOptions().stream, mtq::tasks::LayoutStream::kOther);
  EXPECT_EQ(mtq::tasks::OptionsFromConfig(cfg.env()).stream, mtq::tasks::LayoutStream::kOther);
}

TEST(Protocol, EveryLearnerTrainsAtThePriorsRewardScale) {
  mtq::config::SacConfig v2;
  v2.set_hidden(8);
  v2.set_layers(1);
  mtq::ckpt::Checkpoint c;
  mtq::rl::MtSac(v2, 1).Save(&c);
  EXPECT_FLOAT_EQ(mtq::rl::TrainedRewardScale(c), 1.f);
  mtq::config::SacConfig ten = v2;
  ten.set_reward_scale(10);
  mtq::ckpt::Checkpoint c10;
  mtq::rl::MtSac(ten, 1).Save(&c10);
  EXPECT_FLOAT_EQ(mtq::rl::TrainedRewardScale(c10), 10.f);
  mtq::config::SacConfig v1 = v2;
  v1.set_version(mtq::config::SacConfig::V1);
  mtq::ckpt::Checkpoint c1;
  mtq::rl::MtSac(v1, 1).Save(&c1);
  EXPECT_FLOAT_EQ(mtq::rl::TrainedRewardScale(c1), 2.f);  // SAC v1's default

  SL life;
  EXPECT_FLOAT_EQ(sl::LifeRewardScale(life, c10), 10.f);  // unset: the prior's
  life.set_reward_scale(10);
  EXPECT_FLOAT_EQ(sl::LifeRewardScale(life, c10), 10.f);
  try {
    sl::LifeRewardScale(life, c);
    ADD_FAILURE() << "a life at scale 10 from a prior trained at 1 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("single_life.reward_scale 10"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("sac.reward_scale 1"), std::string::npos);
  }
}

// The screen and its lives for real: the shipped prior's frozen policy over 4
// push layouts of 400 steps (it fails some: the test asserts it has both
// outcomes), the hard-life file, then fine-tune and frozen on exactly the hard
// lives in two shards, and a rerun that adds nothing.
TEST(Protocol, AScreenFindsTheFrozenFailuresAndTheLivesRunExactlyThoseOnce) {
  const fs::path run = FreshDir("mtq_screen");
  const std::string bin = mtq::testing::BinDir() + "/mtq-single-life";
  const std::string root = MTQ_REPO_ROOT;
  const std::string common = bin + " --config " + root + "/deploy/configs/hard_lives.pbtxt" +
                             " --run-dir " + run.string() + " --prior-dir " + root +
                             "/deploy/prior --tasks push --masking off --max-steps 400 2>&1";
  const std::string hard = (run / "hard.jsonl").string();
  auto [rc, out] = mtq::testing::RunCapture(common + " --screen --trials 6 --hard-lives " + hard);
  ASSERT_EQ(rc, 0) << out;
  ASSERT_TRUE(fs::exists(hard)) << out;
  const sl::HardLives h = sl::ReadHardLives(hard);
  EXPECT_EQ(h.screened.at("push"), 6);
  EXPECT_EQ(h.max_steps, 400u);
  EXPECT_EQ(h.prior, sl::LoadPrior(root + "/deploy/prior").checksum);
  // Both outcomes, or the screen would not be shown to tell them apart.
  ASSERT_GT(h.failed.at("push"), 0) << out;
  ASSERT_LT(h.failed.at("push"), 6) << out;
  const auto frozen = sl::ReadResultRows(run / "results");
  for (const auto& [key, line] : frozen) {
    const mtq::Json j = mtq::ParseJson(line);
    const sl::LifeSpec l{j["task"].get<std::string>(), j["seed"].get<uint64_t>(), false};
    const bool listed = std::find(h.lives.begin(), h.lives.end(), l) != h.lives.end();
    EXPECT_EQ(listed, !j["success"].get<bool>()) << line.substr(0, 120);
    EXPECT_EQ(j["reward_scale"].get<double>(), 1.0);
    EXPECT_EQ(j["prior"], h.prior);
  }

  // The hard lives, fine-tune and frozen, in two shards.
  const std::string lives =
      common + " --lives " + hard + " --methods mt-sac-finetune,mt-sac-frozen";
  for (const char* shard : {"0/2", "1/2"}) {
    std::tie(rc, out) = mtq::testing::RunCapture(lives + " --shard " + shard);
    ASSERT_EQ(rc, 0) << out;
  }
  const auto rows = sl::ReadResultRows(run / "results");
  size_t finetune = 0;
  for (const auto& l : h.lives) {
    EXPECT_TRUE(rows.count(mtq::storage::ResultKey(l.task, SL::MT_SAC_FINETUNE, false, l.seed)))
        << l.seed;
    ++finetune;
  }
  EXPECT_EQ(rows.size(), 6 + finetune);  // the screen's frozen rows are the lives' frozen rows
  std::tie(rc, out) = mtq::testing::RunCapture(lives);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("done: 0 lives run"), std::string::npos) << out;
  size_t lines = 0;
  for (const auto& e : fs::directory_iterator(run / "results")) lines += Lines(e.path()).size();
  EXPECT_EQ(lines, rows.size());  // every life's row once, over all files

  // Another prior's hard lives are refused, naming both checksums.
  std::string text = mtq::testing::ReadFile(hard);
  text.replace(text.find(h.prior), h.prior.size(), "0badc0de");
  mtq::testing::WriteFile((run / "other.jsonl").string(), text);
  std::tie(rc, out) =
      mtq::testing::RunCapture(common + " --lives " + (run / "other.jsonl").string());
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("screened with prior 0badc0de"), std::string::npos) << out;
}

// --disc-only: MT-QWALE on the discriminator's reward alone is another
// experiment than MT-QWALE with the env reward: its rows say so and have keys
// of their own, so both live in one run folder and neither passes for the other.
TEST(Protocol, TheDiscriminatorOnlyRewardIsItsOwnExperiment) {
  const fs::path run = FreshDir("mtq_disc_only");
  const std::string root = MTQ_REPO_ROOT;
  const std::string cmd = mtq::testing::BinDir() + "/mtq-single-life --config " + root +
                          "/deploy/configs/hard_lives.pbtxt --run-dir " + run.string() +
                          " --prior-dir " + root +
                          "/deploy/prior --tasks push --trials 1 --max-steps 300 --masking on"
                          " --methods mt-qwale 2>&1";
  for (const std::string extra : {"", " --disc-only", " --disc-only"}) {
    const auto [rc, out] = mtq::testing::RunCapture(cmd + extra);
    ASSERT_EQ(rc, 0) << out;
  }
  const auto rows = sl::ReadResultRows(run / "results");
  ASSERT_EQ(rows.size(), 2u);  // the second --disc-only run found its life done
  const std::string with_env = rows.at("push|mt-qwale|on|100000");
  const std::string disc = rows.at("push|mt-qwale|on|100000|disc");
  EXPECT_EQ(mtq::ParseJson(with_env)["reward"], "disc+env");
  EXPECT_EQ(mtq::ParseJson(disc)["reward"], "disc");
}

// --precision: a life's updates on bf16 products are the same lives under
// another setup: its rows say precision bf16, and a run folder of fp32 rows
// refuses them (and the other way round), naming the field. Where bf16 does
// not run (ONEDNN_MAX_CPU_ISA, as on a CPU without AVX512_BF16), bf16 is an
// error and auto runs fp32 and says why.
TEST(Protocol, APrecisionIsASetupOfItsOwn) {
  const fs::path run = FreshDir("mtq_precision");
  const std::string root = MTQ_REPO_ROOT;
  const std::string cmd = mtq::testing::BinDir() + "/mtq-single-life --config " + root +
                          "/deploy/configs/hard_lives.pbtxt --prior-dir " + root +
                          "/deploy/prior --tasks push --trials 1 --max-steps 1100 --masking off"
                          " --methods mt-sac-finetune --run-dir ";
  const bool bf16 = mtq::nn::GemmAvailable(mtq::nn::GemmBackend::kOneDnnBf16);
  auto [rc, out] = mtq::testing::RunCapture(cmd + (run / "a").string() + " --precision auto 2>&1");
  ASSERT_EQ(rc, 0) << out;
  const auto rows = sl::ReadResultRows(run / "a" / "results");
  ASSERT_EQ(rows.size(), 1u) << out;
  EXPECT_EQ(mtq::ParseJson(rows.begin()->second)["precision"], bf16 ? "bf16" : "fp32");
  EXPECT_NE(out.find(bf16 ? "products: bf16 (onednn-bf16, auto)" : "products: fp32 (eigen, auto"),
            std::string::npos)
      << out;
  std::tie(rc, out) = mtq::testing::RunCapture(cmd + (run / "a").string() +
                                               (bf16 ? " --precision fp32" : " --precision bf16") +
                                               " 2>&1");
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find(bf16 ? "precision bf16, this run fp32" : "bf16 does not run here"),
            std::string::npos)
      << out;
  // The fallback: oneDNN held below AVX512_BF16.
  std::tie(rc, out) = mtq::testing::RunCapture("ONEDNN_MAX_CPU_ISA=AVX512_CORE " + cmd +
                                               (run / "b").string() + " --precision bf16 2>&1");
  EXPECT_NE(rc, 0);
  EXPECT_NE(out.find("single_life.precision: bf16 does not run here: oneDNN's effective ISA"),
            std::string::npos)
      << out;
  std::tie(rc, out) = mtq::testing::RunCapture("ONEDNN_MAX_CPU_ISA=AVX512_CORE " + cmd +
                                               (run / "b").string() + " --precision auto 2>&1");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("products: fp32 (eigen, auto: no bf16 here"), std::string::npos) << out;
  EXPECT_EQ(mtq::ParseJson(sl::ReadResultRows(run / "b" / "results").begin()->second)["precision"],
            "fp32");
}
