// Two real processes exchange typed samples over DDS on this host:
// mtq-heartbeat publishes Status, mtq-status (a separate process) hears it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "tests/common/subprocess.h"

namespace mtq {
namespace {

using testing::BinDir;
using testing::RunCapture;
using testing::Subprocess;

class DdsExchangeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("mtq_dds_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    config_ = (dir_ / "run.pbtxt").string();
    testing::WriteFile(config_, "run_id: \"dds-test\"\ndds { domain_id: " +
                                    std::to_string(testing::UniqueDomain()) + " }\n");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  std::string config_;
};

TEST_F(DdsExchangeTest, HeartbeatIsHeardByAnotherProcess) {
  Subprocess hb({BinDir() + "/mtq-heartbeat", "--config", config_, "--run-dir", dir_.string(),
                 "--id", "5"},
                (dir_ / "hb.out").string());
  const auto [rc, out] = RunCapture(BinDir() + "/mtq-status --config " + config_ +
                                    " --run-dir " + dir_.string() +
                                    " --json --expect 1 --wait-ms 10000 --log-level warn");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\"role\":\"heartbeat\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"id\":5"), std::string::npos) << out;
  EXPECT_NE(out.find("\"beats\":"), std::string::npos) << out;
  EXPECT_NE(out.find("\"pid\":" + std::to_string(hb.pid())), std::string::npos) << out;
  hb.Signal(SIGTERM);
  EXPECT_EQ(hb.Wait(std::chrono::seconds(10)), 0);
  // The log file carries the role and id tag.
  const std::string log = testing::ReadFile((dir_ / "logs" / "heartbeat-5.log").string());
  EXPECT_NE(log.find("[heartbeat:5 pid"), std::string::npos) << log;
}

TEST_F(DdsExchangeTest, ForeignRunIsNotReported) {
  const std::string other = (dir_ / "other.pbtxt").string();
  testing::WriteFile(other, "run_id: \"someone-else\"\ndds { domain_id: " +
                                std::to_string(testing::UniqueDomain()) + " }\n");
  Subprocess hb({BinDir() + "/mtq-heartbeat", "--config", other, "--run-dir", dir_.string()},
                (dir_ / "hb2.out").string());
  const auto [rc, out] = RunCapture(BinDir() + "/mtq-status --config " + config_ +
                                    " --run-dir " + dir_.string() +
                                    " --json --expect 1 --wait-ms 1500 --log-level warn");
  EXPECT_EQ(rc, 1);
  EXPECT_EQ(out, "[]\n");
}

TEST_F(DdsExchangeTest, BadConfigExitsNonZeroWithFileAndLine) {
  const std::string bad = (dir_ / "bad.pbtxt").string();
  testing::WriteFile(bad, "run_id: \"x\"\ndds {\n  domain_id: 999\n}\n");
  const auto [rc, out] = RunCapture(BinDir() + "/mtq-heartbeat --config " + bad + " --run-dir " +
                                    dir_.string() + " 2>&1");
  EXPECT_EQ(rc, 2);
  EXPECT_NE(out.find("bad.pbtxt:3:3: dds.domain_id: 999 is above the maximum 232"),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace mtq
