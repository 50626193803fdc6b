// The distributed single life: the per-life cluster config, and one real life
// (replay, learner, discriminator, actor as processes, through the launcher)
// with the embedded prior, ending in a result row.
#include "single_life/distributed.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "rl/qwale.h"
#include "rl/sac.h"
#include "tests/common/subprocess.h"

namespace {

namespace fs = std::filesystem;
namespace sl = mtq::single_life;
using SL = mtq::config::SingleLifeConfig;
using mtq::testing::RunCapture;

mtq::config::RunConfig Base() {
  mtq::config::RunConfig c;
  c.set_seed(3);
  c.mutable_sac()->set_num_tasks(7);
  c.mutable_sac()->set_batch_size(64);
  c.mutable_single_life()->set_max_steps(2000);
  c.mutable_single_life()->set_learning_starts(300);
  return c;
}

int Count(const mtq::config::RunConfig& c, const std::string& role) {
  int n = 0;
  for (const auto& p : c.cluster().process()) n += p.role() == role;
  return n;
}

TEST(DistributedLife, QwaleConfigWiresTheFourRoles) {
  const auto c = sl::DistributedLifeConfig(Base(), "drawer-close", SL::MT_QWALE, true, 7, "/p");
  for (const char* role : {"replay", "learner", "discriminator", "actor"})
    EXPECT_EQ(Count(c, role), 1) << role;
  EXPECT_EQ(c.env().tasks_size(), 1);
  EXPECT_EQ(c.env().tasks(0), "drawer-close");
  EXPECT_TRUE(c.env().mask_goal());
  EXPECT_FLOAT_EQ(c.env().novelty_radius(), 0.3f);  // the default novelty when the base has none
  EXPECT_TRUE(c.actor().single_life());
  EXPECT_EQ(c.single_life().trial_seed(), 7u);
  ASSERT_EQ(c.single_life().methods_size(), 1);
  EXPECT_EQ(c.single_life().methods(0), SL::MT_QWALE);
  EXPECT_TRUE(c.learner().qwale_reward());
  EXPECT_EQ(c.learner().init_checkpoint(), "/p/checkpoint.bin");
  EXPECT_EQ(c.learner().sample_table(), "uniform");
  EXPECT_FALSE(c.replay().persist());
  EXPECT_EQ(c.replay().prior_dataset(), "/p/prior.mtqd");
  EXPECT_EQ(c.replay().min_size_to_sample(), 300u);        // learning_starts
  EXPECT_FLOAT_EQ(c.replay().samples_per_insert(), 64.f);  // one batch per env step
  EXPECT_EQ(c.discriminator().life_task(), 4);  // drawer-close's id: the off-task weighting
  EXPECT_EQ(c.discriminator().prior_checkpoint(), "/p/checkpoint.bin");
}

TEST(DistributedLife, TheLearnerIsBuiltAsThePriorWas) {
  mtq::config::SacConfig prior_cfg;
  prior_cfg.set_hidden(32);
  prior_cfg.set_critic_layer_norm(true);
  mtq::ckpt::Checkpoint prior;
  mtq::rl::MtSac(prior_cfg, 1).Save(&prior);
  auto base = Base();
  base.mutable_sac()->set_critic_lr(1e-4f);
  const auto c =
      sl::DistributedLifeConfig(base, "push", SL::MT_SAC_FINETUNE, false, 1, "/p", &prior);
  EXPECT_EQ(c.sac().hidden(), 32u) << "the prior's shape";
  EXPECT_TRUE(c.sac().critic_layer_norm());
  EXPECT_FLOAT_EQ(c.sac().critic_lr(), 1e-4f) << "the life's learning settings";
  const auto without = sl::DistributedLifeConfig(base, "push", SL::MT_SAC_FINETUNE, false, 1, "/p");
  EXPECT_EQ(without.sac().hidden(), base.sac().hidden());
}

TEST(DistributedLife, EnvRewardVariantIsQwaleWithTheSeedsScaling) {
  const auto plain = sl::DistributedLifeConfig(Base(), "push", SL::MT_QWALE, false, 1, "/p");
  EXPECT_EQ(mtq::rl::EnvRewardOf(plain.single_life().methods(0), plain.single_life()),
            mtq::rl::EnvReward::kInsideScale);
  const auto c = sl::DistributedLifeConfig(Base(), "push", SL::MT_QWALE_ENV_REWARD, false, 1, "/p");
  EXPECT_EQ(Count(c, "discriminator"), 1);
  EXPECT_TRUE(c.learner().qwale_reward());
  EXPECT_EQ(mtq::rl::EnvRewardOf(c.single_life().methods(0), c.single_life()),
            mtq::rl::EnvReward::kOutsideScale);
  EXPECT_EQ(c.single_life().methods(0), SL::MT_QWALE_ENV_REWARD);
  EXPECT_EQ(c.discriminator().prior_checkpoint(), "/p/checkpoint.bin");
}

TEST(DistributedLife, OwnTaskShareIsRefusedNotIgnored) {
  auto base = Base();
  base.mutable_single_life()->set_own_task_share(0.5f);
  EXPECT_THROW(sl::DistributedLifeConfig(base, "push", SL::MT_QWALE, false, 1, "/p"),
               std::invalid_argument);
}

TEST(DistributedLife, FinetuneHasNoDiscriminatorAndFrozenIsRefused) {
  const auto c = sl::DistributedLifeConfig(Base(), "push", SL::MT_SAC_FINETUNE, false, 1, "/p");
  EXPECT_EQ(Count(c, "discriminator"), 0);
  EXPECT_FALSE(c.learner().qwale_reward());
  EXPECT_FALSE(c.env().mask_goal());
  EXPECT_THROW(sl::DistributedLifeConfig(Base(), "push", SL::MT_SAC_FROZEN, false, 1, "/p"),
               std::invalid_argument);
  EXPECT_THROW(sl::DistributedLifeConfig(Base(), "reach", SL::MT_QWALE, false, 1, "/p"),
               std::invalid_argument);  // id 7: outside the 7-task prior
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The largest integer value of "key" in a JSONL file (-1 if none).
int64_t MaxOf(const fs::path& file, const std::string& key) {
  const std::string text = Slurp(file);
  const std::regex re("\"" + key + "\":([0-9]+)");
  int64_t best = -1;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    best = std::max<int64_t>(best, std::stoll((*it)[1]));
  return best;
}

TEST(DistributedLife, OneRealLifeThroughTheLauncher) {
  const std::string root = MTQ_REPO_ROOT;
  const fs::path dir = fs::temp_directory_path() / ("mtq_dlife_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string config = (dir / "life.pbtxt").string();
  mtq::testing::WriteFile(config, "run_id: \"dlife\"\nseed: 1\ndds { domain_id: " +
                                      std::to_string(mtq::testing::UniqueDomain(41)) + " }\n" + R"(
env { novelty_radius: 0.3 }
sac { batch_size: 64 hidden: 256 layers: 2 num_tasks: 7 }
discriminator { batch_size: 64 min_online: 100 }
single_life { max_steps: 1200 learning_starts: 200 trials_per_task: 1 methods: MT_QWALE prior_dir: "deploy/prior" }
)");
  const fs::path run = dir / "run";
  const auto [rc, out] =
      RunCapture("MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + mtq::testing::BinDir() + " " + root +
                 "/launch/mtq single-life " + config + " --run-dir " + run.string() +
                 " --distributed --tasks pick-place --masking off"
                 " --no-report 2>&1");
  ASSERT_EQ(rc, 0) << out;
  // The row: the same format as lockstep, marked distributed.
  const std::string rows = Slurp(run / "results" / "lives.jsonl");
  EXPECT_NE(rows.find("\"task\":\"pick-place\""), std::string::npos) << rows;
  EXPECT_NE(rows.find("\"method\":\"mt-qwale\""), std::string::npos) << rows;
  EXPECT_NE(rows.find("\"mode\":\"distributed\""), std::string::npos) << rows;
  EXPECT_NE(rows.find("\"trajectory\":[["), std::string::npos) << rows;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(rows, m, std::regex("\"steps\":([0-9]+)"))) << rows;
  const int64_t steps = std::stoll(m[1]);
  EXPECT_GT(steps, 0);
  EXPECT_LE(steps, 1200);
  // Inside the life: the learner started from the prior, trained online on
  // the discriminator's reward; the discriminator trained after min_online.
  const fs::path life = run / "lives" / "pick-place_mt-qwale_off_100000" / "run";
  const std::string learner_log = Slurp(life / "logs" / "learner-0.log");
  EXPECT_NE(learner_log.find("initialised from"), std::string::npos) << learner_log;
  // Pick-place: the prior never solves it, so the life runs past learning_starts.
  ASSERT_GT(steps, 600) << rows;
  EXPECT_NE(learner_log.find("first discriminator received"), std::string::npos) << learner_log;
  EXPECT_GT(MaxOf(life / "metrics" / "learner-0.jsonl", "discriminator_version"), 0);
  EXPECT_GT(MaxOf(life / "metrics" / "discriminator-0.jsonl", "updates"), 0);
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
