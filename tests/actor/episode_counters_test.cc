// actor/episode_counters: round trip, and a missing or corrupt file gives a
// fresh start (with the reason) rather than a crash or a wrong schedule.
#include "actor/episode_counters.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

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

// Run folders of session 6 hold v1 files, without the env-step count.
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
  EXPECT_NE(error.find("not an episode counter file"), std::string::npos) << error;
  WriteRaw("mtq-actor-episodes-v2");  // cut short after the magic line
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_NE(error.find(path_ + ":2: malformed env_steps line \"\""), std::string::npos) << error;
  WriteRaw("mtq-actor-episodes-v3\nenv_steps 5\n");  // a later format is named, not guessed at
  EXPECT_TRUE(ReadEpisodeCounters(path_, &error).tasks.empty());
  EXPECT_NE(error.find("first line \"mtq-actor-episodes-v3\""), std::string::npos) << error;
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
