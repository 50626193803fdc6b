// actor/episode_counters: round trip, and a missing or corrupt file gives a
// fresh start (with the reason) rather than a crash or a wrong schedule; what
// is saved between episodes when other envs are mid-episode, mid-eval, or the
// budget is spent.
#include "actor/episode_counters.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "actor/actor_service.h"

namespace mtq::actor {
namespace {

namespace fs = std::filesystem;

class EpisodeCountersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mtq_episodes_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    path_ = EpisodeCountersPath(dir_.string(), 3);
    fs::create_directories(fs::path(path_).parent_path());  // as the actor does at start
  }
  void TearDown() override { fs::remove_all(dir_); }
  void WriteRaw(const std::string& text) {
    fs::create_directories(fs::path(path_).parent_path());
    std::ofstream(path_) << text;
  }
  fs::path dir_;
  std::string path_;
};

TEST_F(EpisodeCountersTest, RoundTripsInTheActorLogFolder) {
  EXPECT_EQ(path_, (dir_ / "actor_log" / "actor-3.episodes").string());
  ASSERT_EQ(WriteEpisodeCounters(path_, {206500, {{0, 412, 413}, {5, 7, 7}}}), "");
  std::string error;
  const EpisodeCounters back = ReadEpisodeCounters(path_, &error);
  EXPECT_EQ(error, "");
  EXPECT_EQ(back.env_steps, 206500u);
  ASSERT_EQ(back.tasks.size(), 2u);
  EXPECT_EQ(back.tasks[0].task_id, 0);
  EXPECT_EQ(back.tasks[0].episodes, 412u);
  EXPECT_EQ(back.tasks[0].seed_counter, 413u);
  EXPECT_EQ(back.tasks[1].task_id, 5);
  EXPECT_EQ(back.tasks[1].episodes, 7u);
  // Rewritten in place, no temp file left.
  ASSERT_EQ(WriteEpisodeCounters(path_, {207000, {{0, 413, 414}}}), "");
  EXPECT_EQ(ReadEpisodeCounters(path_, &error).tasks.at(0).episodes, 413u);
  EXPECT_EQ(std::distance(fs::directory_iterator(fs::path(path_).parent_path()),
                          fs::directory_iterator()),
            1);
}

// The file is Protobuf text (idl/state.proto), readable as it stands.
TEST_F(EpisodeCountersTest, IsWrittenAsProtobufText) {
  ASSERT_EQ(WriteEpisodeCounters(path_, {206500, {{0, 412, 413}}}), "");
  std::stringstream text;
  text << std::ifstream(path_).rdbuf();
  EXPECT_NE(text.str().find("env_steps: 206500"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("task {"), std::string::npos) << text.str();
}

// Run folders of sessions 7-10 hold plain-text v2 files.
TEST_F(EpisodeCountersTest, ReadsAPlainTextVersionTwoFile) {
  WriteRaw("mtq-actor-episodes-v2\nenv_steps 206500\n0 412 413\n5 7 7\n");
  std::string error;
  const EpisodeCounters back = ReadEpisodeCounters(path_, &error);
  EXPECT_EQ(error, "");
  EXPECT_EQ(back.env_steps, 206500u);
  ASSERT_EQ(back.tasks.size(), 2u);
  EXPECT_EQ(back.tasks[1].task_id, 5);
  EXPECT_EQ(back.tasks[1].seed_counter, 7u);
}

// Older run folders hold v1 files, without the env-step count.
TEST_F(EpisodeCountersTest, ReadsAVersionOneFileWithZeroEnvSteps) {
  WriteRaw("mtq-actor-episodes-v1\n0 412 413\n");
  std::string error;
  const EpisodeCounters back = ReadEpisodeCounters(path_, &error);
  EXPECT_EQ(error, "");
  EXPECT_EQ(back.env_steps, 0u);
  ASSERT_EQ(back.tasks.size(), 1u);
  EXPECT_EQ(back.tasks[0].episodes, 412u);
}

TEST_F(EpisodeCountersTest, MissingIsAFreshStartWithoutAnError) {
  std::string error = "stale";
  const EpisodeCounters back = ReadEpisodeCounters(path_, &error);
  EXPECT_TRUE(back.tasks.empty());
  EXPECT_EQ(back.env_steps, 0u);
  EXPECT_EQ(error, "");
}

TEST_F(EpisodeCountersTest, CorruptIsAFreshStartWithTheReason) {
  std::string error;
  WriteRaw("something else\n0 1 1\n");
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_EQ(error.rfind(path_ + ":1:", 0), 0u) << error;
  WriteRaw("env_steps: 5\ntask { task_id: 1 episodes: 2 }\ntask { task_id: 3 episodes: x }\n");
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_EQ(error.rfind(path_ + ":3:", 0), 0u) << error;
  WriteRaw("task { task_id: -2 episodes: 2 }\n");
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_NE(error.find("task_id -2 is negative"), std::string::npos) << error;
  WriteRaw("samples_per_insert: 4\n");  // another state file is not taken for this one
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_NE(error.find("samples_per_insert"), std::string::npos) << error;
  WriteRaw("mtq-actor-episodes-v2");  // cut short after the magic line
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_NE(error.find(path_ + ":2: malformed env_steps line \"\""), std::string::npos) << error;
  for (const char* line : {"env_steps -1", "env_steps", "steps 5", "env_steps 5 6", ""}) {
    WriteRaw(std::string("mtq-actor-episodes-v2\n") + line + "\n3 2 2\n");
    const EpisodeCounters back = ReadEpisodeCounters(path_, &error);
    EXPECT_TRUE(back.tasks.empty()) << line;
    EXPECT_EQ(back.env_steps, 0u) << line;
    EXPECT_NE(error.find(path_ + ":2: malformed env_steps line"), std::string::npos) << error;
  }
  for (const char* line :
       {"0 -1 4", "0 4 -1", "-2 4 4", "0 4", "0 4 4 extra", "0 x 4", "0 99999999999 4"}) {
    WriteRaw(std::string("mtq-actor-episodes-v2\nenv_steps 1000\n3 2 2\n") + line + "\n");
    const EpisodeCounters back = ReadEpisodeCounters(path_, &error);
    EXPECT_TRUE(back.tasks.empty()) << line;
    EXPECT_EQ(back.env_steps, 0u) << line;
    EXPECT_NE(error.find(path_ + ":4: malformed counter line"), std::string::npos) << error;
  }
}

// Two tasks: task 0 (index 0) has just ended its 4th episode at step 500 of
// it; task 5 is 120 steps into its 3rd. A restart redoes task 5's episode:
// it must draw the same seed (seed_counter given back) and count its steps
// again (not counted now); task 0's finished episode stays counted.
TEST(CountersBetweenEpisodesTest, AMidEpisodeEnvGivesBackItsSeedAndItsSteps) {
  const EpisodeCounters c =
      CountersBetweenEpisodes(2620, {{0, 4, 4, 500, false}, {5, 2, 3, 120, false}}, /*finished=*/0);
  EXPECT_EQ(c.env_steps, 2500u);
  ASSERT_EQ(c.tasks.size(), 2u);
  EXPECT_EQ(c.tasks[0].task_id, 0);
  EXPECT_EQ(c.tasks[0].episodes, 4u);
  EXPECT_EQ(c.tasks[0].seed_counter, 4u);
  EXPECT_EQ(c.tasks[1].task_id, 5);
  EXPECT_EQ(c.tasks[1].episodes, 2u);
  EXPECT_EQ(c.tasks[1].seed_counter, 2u);
  // The other way round: task 5's env is the finished one.
  const EpisodeCounters d =
      CountersBetweenEpisodes(2620, {{0, 4, 5, 120, false}, {5, 3, 3, 500, false}}, /*finished=*/1);
  EXPECT_EQ(d.env_steps, 2500u);
  EXPECT_EQ(d.tasks[0].seed_counter, 4u);
  EXPECT_EQ(d.tasks[1].seed_counter, 3u);
}

// An eval episode's steps were never counted (no transition is sent), so a
// mid-eval env takes nothing off the count; it still gives back its seed.
TEST(CountersBetweenEpisodesTest, AMidEvalEnvTakesNoStepsOff) {
  const EpisodeCounters c =
      CountersBetweenEpisodes(2500, {{0, 4, 4, 500, false}, {5, 9, 10, 120, true}}, /*finished=*/0);
  EXPECT_EQ(c.env_steps, 2500u);
  EXPECT_EQ(c.tasks[1].episodes, 9u);
  EXPECT_EQ(c.tasks[1].seed_counter, 9u);
}

// max_env_steps reached mid-episode everywhere: nothing is redone, so every
// step counts and no seed is given back (a restart with the same budget
// takes no step; one with a larger budget starts fresh episodes).
TEST(CountersBetweenEpisodesTest, ASpentBudgetCountsEveryStep) {
  const EpisodeCounters c =
      CountersBetweenEpisodes(4000, {{0, 4, 5, 250, false}, {5, 3, 4, 250, false}}, kBudgetSpent);
  EXPECT_EQ(c.env_steps, 4000u);
  EXPECT_EQ(c.tasks[0].seed_counter, 5u);
  EXPECT_EQ(c.tasks[1].seed_counter, 4u);
  // Neither count goes below zero, whatever it is given.
  const EpisodeCounters d =
      CountersBetweenEpisodes(100, {{0, 0, 1, 0, false}, {5, 0, 0, 300, false}}, 0);
  EXPECT_EQ(d.env_steps, 0u);
  EXPECT_EQ(d.tasks[1].seed_counter, 0u);
}

// The schedule the counters resume: p_start (n - i) / n, then 0.
TEST(ExpertProbabilityTest, FallsLinearlyToZeroOverTheFirstNEpisodes) {
  EXPECT_FLOAT_EQ(ExpertProbability(0.5f, 600, 0), 0.5f);
  EXPECT_FLOAT_EQ(ExpertProbability(0.5f, 600, 300), 0.25f);
  EXPECT_FLOAT_EQ(ExpertProbability(0.5f, 600, 600), 0.f);
  EXPECT_FLOAT_EQ(ExpertProbability(0.5f, 600, 5000), 0.f);
  EXPECT_FLOAT_EQ(ExpertProbability(0.5f, 0, 0), 0.f);
}

}  // namespace
}  // namespace mtq::actor
