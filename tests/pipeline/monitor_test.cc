// `launch/mtq monitor` in a real terminal (tmux) against a real cluster: it
// shows every process and the learner's updates/s, holds back no one (the
// actor pauses when the replay server stops, the monitor attached), marks a
// kill -9'd actor silent, and `q` ends it with status 0 and the terminal
// restored.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tests/common/cluster.h"
#include "tests/common/subprocess.h"

namespace mtq::testing {
namespace {

class MonitorTest : public ClusterTest {
 protected:
  void SetUp() override {
    if (std::system("command -v tmux >/dev/null 2>&1") != 0)
      GTEST_SKIP() << "no tmux (launch/setup.sh --test installs it)";
    session_ = UniqueName("mtq-monitor-test-");  // tmux sessions are per user, not per run
    WriteConfig("monitor-test", 5,
                TinyFourRoleCluster("samples_per_insert: 16 error_buffer: 4000", 100));
  }
  void TearDown() override {
    if (!session_.empty()) RunCapture("tmux kill-session -t " + session_ + " 2>/dev/null");
    ClusterTest::TearDown();
  }
  std::string Screen() { return RunCapture("tmux capture-pane -p -t " + session_).second; }
  // Polls the screen until pred; returns the last screen.
  template <typename Pred>
  std::string ScreenUntil(Pred pred, double seconds) {
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<int>(seconds * 1000));
    std::string s;
    do {
      s = Screen();
      if (pred(s)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    } while (std::chrono::steady_clock::now() < until);
    return s;
  }
  std::string session_;
};

double UpdatesPerS(const std::string& screen) {
  std::smatch m;
  static const std::regex re("LEARNER 0  updates/s ([0-9.]+)");
  return std::regex_search(screen, m, re) ? std::stod(m[1]) : 0;
}

TEST_F(MonitorTest, ShowsTheClusterHoldsBackNoOneMarksAKilledActorSilentAndQuitsCleanly) {
  Up();
  const std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "learner", "update_step") >= 20; }, 90);
  ASSERT_GE(CounterOf(json, "learner", "update_step"), 20) << json;

  const std::string exit_file = (dir_ / "monitor.exit").string();
  const std::string cmd = "MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " " + kRoot +
                          "/launch/mtq monitor --run-dir " + run_dir_ + "; echo EXIT=$? > " +
                          exit_file + "; sleep 60";
  ASSERT_EQ(
      std::system(("tmux new-session -d -s " + session_ + " -x 180 -y 60 '" + cmd + "'").c_str()),
      0);

  // Every process listed: a frame drawn between two of a process's status
  // samples can miss its row (seen once in CI: replay:0 absent for a frame).
  std::string screen = ScreenUntil(
      [](const std::string& s) {
        for (const char* p : {"replay:0", "learner:0", "actor:0", "discriminator:0"})
          if (s.find(p) == std::string::npos) return false;
        return UpdatesPerS(s) > 0 && s.find("ALERTS  none") != std::string::npos;
      },
      30);
  for (const char* p : {"replay:0", "learner:0", "actor:0", "discriminator:0"})
    EXPECT_NE(screen.find(p), std::string::npos) << p << " missing:\n" << screen;
  EXPECT_GT(UpdatesPerS(screen), 0) << screen;
  EXPECT_NE(screen.find("ALERTS  none"), std::string::npos) << screen;

  // The monitor takes no part in flow control: with it attached and the
  // replay server stopped, the actor still pauses.
  const int64_t replay_pid = CounterOf(json, "replay", "pid");
  ASSERT_GT(replay_pid, 1) << json;
  ASSERT_EQ(::kill(static_cast<pid_t>(replay_pid), SIGSTOP), 0);
  // What was in flight drains, then the actor stands still (two reads 1.5 s apart agree).
  int64_t steps_then = -1, steps_now = CounterOf(LiveStatus(), "actor", "env_steps");
  const auto stand_still_by = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (steps_now != steps_then && std::chrono::steady_clock::now() < stand_still_by) {
    steps_then = steps_now;
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    steps_now = CounterOf(LiveStatus(), "actor", "env_steps");
  }
  ::kill(static_cast<pid_t>(replay_pid), SIGCONT);
  EXPECT_GT(steps_then, 0);
  EXPECT_EQ(steps_now, steps_then) << "the actor kept stepping with the replay server stopped";
  EXPECT_NE(Screen().find("actor:0"), std::string::npos);

  const int64_t actor_pid = CounterOf(json, "actor", "pid");
  ASSERT_GT(actor_pid, 1) << json;
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(static_cast<pid_t>(actor_pid), SIGKILL), 0);
  screen = ScreenUntil(
      [](const std::string& s) { return s.find("! actor:0 silent for") != std::string::npos; }, 10);
  const double after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  EXPECT_NE(screen.find("! actor:0 silent for"), std::string::npos) << screen;
  // 2 s without a status, then the next redraw (0.5 s) of the next feed line (0.5 s).
  EXPECT_LT(after_s, 4.5) << screen;
  std::cout << "actor shown silent " << after_s << " s after kill -9\n";

  ASSERT_EQ(RunCapture("tmux send-keys -t " + session_ + " q").first, 0);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (ReadFile(exit_file).empty() && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(ReadFile(exit_file), "EXIT=0\n");
  // curses gave the screen back: nothing of the dashboard is left on it.
  screen = Screen();
  EXPECT_EQ(screen.find("PROCESSES"), std::string::npos) << screen;
}

}  // namespace
}  // namespace mtq::testing
