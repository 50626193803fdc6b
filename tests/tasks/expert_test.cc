// Scripted experts solve every task at the training layout, under novelty
// and over Meta-World's random layouts; a random policy does not (except on reach).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tasks/runner.h"
#include "tasks/task.h"

namespace mtq::tasks {
namespace {

constexpr int kEpisodes = 50;

class Expert : public ::testing::TestWithParam<std::string> {};

std::string ParamName(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  for (char& c : s) {
    if (c == '-') c = '_';
  }
  return s;
}

INSTANTIATE_TEST_SUITE_P(All, Expert, ::testing::ValuesIn(TaskNames()), ParamName);

// Random actions: every task but reach, which a random policy solves by design.
class RandomActions : public ::testing::TestWithParam<std::string> {};

std::vector<std::string> TasksButReach() {
  std::vector<std::string> names;
  for (const std::string& name : TaskNames()) {
    if (name != "reach") names.push_back(name);
  }
  return names;
}

INSTANTIATE_TEST_SUITE_P(All, RandomActions, ::testing::ValuesIn(TasksButReach()), ParamName);

TEST_P(Expert, SolvesTrainingLayout) {
  // the layout is fixed, so all episodes share it (seeds change nothing else)
  const EvalResult r = Evaluate(GetParam(), PolicyKind::kScripted, kEpisodes, 100, {}, true);
  EXPECT_GE(r.success_rate, 0.95) << r.successes << "/" << r.episodes;
  EXPECT_EQ(r.unstable, 0);
}

TEST_P(Expert, SolvesUnderNovelty) {
  TaskOptions o;
  o.novelty_radius = 0.3f;
  const EvalResult r = Evaluate(GetParam(), PolicyKind::kScripted, kEpisodes, 1000, o, true);
  EXPECT_GE(r.success_rate, 0.90) << r.successes << "/" << r.episodes;
  EXPECT_EQ(r.unstable, 0);
}

TEST_P(Expert, SolvesMetaWorldsRandomLayouts) {
  TaskOptions o;
  o.layout = LayoutKind::kMetaWorld;
  const EvalResult r = Evaluate(GetParam(), PolicyKind::kScripted, kEpisodes, 2000, o, true);
  EXPECT_GE(r.success_rate, 0.95) << r.successes << "/" << r.episodes;
  EXPECT_EQ(r.unstable, 0);
}

TEST_P(RandomActions, RarelySucceed) {
  const EvalResult r = Evaluate(GetParam(), PolicyKind::kRandom, kEpisodes, 7, {}, true);
  EXPECT_LT(r.success_rate, 0.20) << r.successes << "/" << r.episodes;
  EXPECT_EQ(r.unstable, 0);
}

TEST(Expert, SuccessHoldsAfterTheExpertFinishes) {
  // success is a state, not a flicker: the expert keeps it for the episode
  for (const auto& name : TaskNames()) {
    TaskOptions o;
    o.max_episode_steps = 200;
    auto t = MakeTask(name, o);
    auto p = MakeScriptedPolicy(name);
    StepResult r;
    while (!r.truncated) r = t->Step(p->Act(t->observation()));
    EXPECT_TRUE(r.success) << name;
  }
}

}  // namespace
}  // namespace mtq::tasks
