// The single life's novelty specs (tasks/novelty.h): what each part sets, what
// is refused, and that a dynamics preset changes the physics the task runs.
#include "tasks/novelty.h"

#include <cmath>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "tasks/task.h"

namespace mtq::tasks {
namespace {

TEST(Novelty, TheSeedsLayoutMovesObjectsWithinTheSeedRadius) {
  TaskOptions o;
  ApplyNovelty("layout", &o);
  EXPECT_FLOAT_EQ(o.novelty_radius, kSeedNoveltyRadius);
  EXPECT_FLOAT_EQ(o.gravity_scale, 1);
  EXPECT_FLOAT_EQ(o.mass_scale, 1);

  TaskOptions wider;
  wider.novelty_radius = 0.1f;  // the config's radius wins over the seed's
  ApplyNovelty("layout", &wider);
  EXPECT_FLOAT_EQ(wider.novelty_radius, 0.1f);
}

// Layouts that train, evaluate or select a prior never are a life's: the two
// streams share no layout over 10,000 seeds per task, while each stream gives
// the same layout for the same seed (the control: equality is detectable).
TEST(Novelty, EvaluationLayoutsAreNeverLifeLayouts) {
  TaskOptions eval;  // the default stream: training, evaluation, tools
  ApplyNovelty("layout", &eval);
  TaskOptions life = eval;
  life.stream = LayoutStream::kLife;
  const auto key = [](const Layout& l) {
    return std::to_string(l.object[0]) + "," + std::to_string(l.object[1]) + "," +
           std::to_string(l.object[2]) + "," + std::to_string(l.goal[0]) + "," +
           std::to_string(l.goal[1]) + "," + std::to_string(l.goal[2]);
  };
  for (const std::string& name : MtQwaleTasks()) {
    const auto a = MakeTask(name, life), b = MakeTask(name, eval), a2 = MakeTask(name, life);
    std::set<std::string> lives;
    for (uint64_t seed = 0; seed < 10000; ++seed) {
      lives.insert(key(a->SampleLayout(100000 + seed)));
      ASSERT_EQ(key(a->SampleLayout(100000 + seed)), key(a2->SampleLayout(100000 + seed)));
    }
    EXPECT_GT(lives.size(), 9990u) << name;  // distinct seeds, distinct layouts
    int shared = 0;
    for (uint64_t seed = 0; seed < 10000; ++seed)
      shared += lives.count(key(b->SampleLayout(100000 + seed)));
    EXPECT_EQ(shared, 0) << name;
  }
}

TEST(Novelty, ADynamicsPresetAloneKeepsTheTrainingLayout) {
  TaskOptions o;
  o.novelty_radius = 0.3f;
  o.layout = LayoutKind::kMetaWorld;
  ApplyNovelty("mass-3", &o);
  EXPECT_EQ(o.layout, LayoutKind::kNominal);
  EXPECT_FLOAT_EQ(o.novelty_radius, 0);
  EXPECT_FLOAT_EQ(o.mass_scale, 3);
}

TEST(Novelty, LayoutAndOnePresetCombine) {
  TaskOptions o;
  ApplyNovelty("layout+gravity-1.5", &o);
  EXPECT_FLOAT_EQ(o.novelty_radius, kSeedNoveltyRadius);
  EXPECT_FLOAT_EQ(o.gravity_scale, 1.5f);
  const Novelty n = ParseNovelty("friction-0.3+layout");
  EXPECT_TRUE(n.moves_objects);
  EXPECT_EQ(n.dynamics, "friction-0.3");
}

TEST(Novelty, OneSpellingWhateverTheOrder) {
  EXPECT_EQ(CanonicalNovelty("mass-3+layout"), "layout+mass-3");
  EXPECT_EQ(CanonicalNovelty("layout+mass-3"), "layout+mass-3");
  EXPECT_EQ(CanonicalNovelty("layout"), "layout");
  EXPECT_EQ(CanonicalNovelty("wind"), "wind");
  EXPECT_THROW(CanonicalNovelty("wind+wind"), std::invalid_argument);
}

TEST(Novelty, EveryPresetChangesSomething) {
  for (const auto& name : DynamicsPresetNames()) {
    TaskOptions o;
    ApplyDynamicsPreset(name, &o);
    const bool changed = o.gravity_scale != 1 || o.friction_scale != 1 || o.mass_scale != 1 ||
                         o.wind[0] != 0 || o.wind[1] != 0 || o.wind[2] != 0;
    EXPECT_TRUE(changed) << name;
  }
}

TEST(Novelty, AnyStrengthOfAKind) {
  TaskOptions o;
  ApplyDynamicsPreset("wind-3", &o);
  EXPECT_NEAR(std::hypot(o.wind[0], o.wind[1]), 3, 1e-5);
  EXPECT_FLOAT_EQ(o.wind[2], 0);
  TaskOptions w;
  ApplyDynamicsPreset("wind", &w);
  EXPECT_NEAR(std::hypot(w.wind[0], w.wind[1]), 1, 1e-5);
  ApplyDynamicsPreset("mass-10", &o);
  ApplyDynamicsPreset("friction-0.1", &o);
  ApplyDynamicsPreset("gravity-2", &o);
  EXPECT_FLOAT_EQ(o.mass_scale, 10);
  EXPECT_FLOAT_EQ(o.friction_scale, 0.1f);
  EXPECT_FLOAT_EQ(o.gravity_scale, 2);
  EXPECT_EQ(CanonicalNovelty("wind-3+layout"), "layout+wind-3");
}

TEST(Novelty, UnknownOrMalformedSpecsAreRefusedNamingThePart) {
  for (const char* bad : {"", "gravity-20", "gravity-x", "mass-0", "wind-", "gust-2", "layout+",
                          "+layout", "layout+layout", "wind+mass-3", "layout++wind"}) {
    try {
      ParseNovelty(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("novelty"), std::string::npos) << e.what();
    }
  }
  try {
    ParseNovelty("layout+gravity-20");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'gravity-20'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(0, 10]"), std::string::npos) << e.what();
  }
  try {
    ParseNovelty("layout+gust-2");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("friction-0.3"), std::string::npos) << e.what();
  }
  TaskOptions o;
  EXPECT_THROW(ApplyDynamicsPreset("layout", &o), std::invalid_argument);
}

// The window is a 1 kg slide along x: the wind preset must move it while the
// arm holds still, and the training dynamics must not.
TEST(Novelty, TheWindPushesTheWindowTheArmDoesNotTouch) {
  const auto drift = [](const std::string& spec) {
    TaskOptions o;
    ApplyNovelty(spec, &o);
    auto t = MakeTask("window-open", o);
    t->Reset(3);
    const auto start = t->info().object;
    for (int i = 0; i < 100; ++i) t->Step(Action{0, 0, 0, -1});
    const auto end = t->info().object;
    return std::hypot(end[0] - start[0], end[1] - start[1]);
  };
  EXPECT_LT(drift("layout"), 1e-3);
  EXPECT_GT(drift("wind"), 5e-3);
}

}  // namespace
}  // namespace mtq::tasks
