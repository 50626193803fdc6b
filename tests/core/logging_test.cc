#include "core/logging.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

namespace mtq {
namespace {

TEST(LoggingTest, EveryLineCarriesRoleIdAndGoesToTheRunFolder) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("mtq_log_test_" + std::to_string(::getpid()));
  InitLogging("learner", 3, dir.string(), "debug");
  spdlog::debug("first line");
  spdlog::warn("second line");
  spdlog::default_logger()->flush();
  std::ifstream in(dir / "logs" / "learner-3.log");
  ASSERT_TRUE(in.good());
  std::string line;
  int lines = 0;
  const std::string tag = "[learner:3 pid " + std::to_string(::getpid()) + "]";
  while (std::getline(in, line)) {
    ++lines;
    EXPECT_NE(line.find(tag), std::string::npos) << line;
  }
  EXPECT_EQ(lines, 2);
  std::filesystem::remove_all(dir);
}

TEST(LoggingTest, RejectsUnknownLevel) {
  EXPECT_THROW(InitLogging("actor", 0, "", "loud"), std::invalid_argument);
}

TEST(LoggingTest, RateLimitedLogSwallowsBursts) {
  RateLimitedLog log(std::chrono::seconds(10));
  uint64_t suppressed = 99;
  EXPECT_TRUE(log.Allow(&suppressed));
  EXPECT_EQ(suppressed, 0u);
  EXPECT_FALSE(log.Allow(nullptr));
  EXPECT_FALSE(log.Allow(nullptr));
}

}  // namespace
}  // namespace mtq
