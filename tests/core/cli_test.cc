#include "core/cli.h"

#include <gtest/gtest.h>

namespace mtq {
namespace {

TEST(CliTest, ParsesCommonAndExtraFlags) {
  FlagParser p("mtq-test", "test");
  CommonFlags common;
  common.Register(&p);
  int64_t n = 3;
  bool json = false;
  double x = 0;
  p.AddInt("n", &n, "n");
  p.AddBool("json", &json, "json");
  p.AddDouble("x", &x, "x");
  ASSERT_TRUE(p.Parse(std::vector<std::string>{"--config", "a.pbtxt", "--run-dir=runs/x", "--id",
                                               "4", "--json", "--x=0.5", "pos"}));
  EXPECT_EQ(common.config, "a.pbtxt");
  EXPECT_EQ(common.run_dir, "runs/x");
  EXPECT_EQ(common.id, 4u);
  EXPECT_EQ(common.log_level, "info");
  EXPECT_EQ(n, 3);
  EXPECT_TRUE(json);
  EXPECT_DOUBLE_EQ(x, 0.5);
  ASSERT_EQ(p.positional().size(), 1u);
  EXPECT_EQ(p.positional()[0], "pos");
}

TEST(CliTest, RejectsUnknownAndMalformed) {
  FlagParser p("mtq-test", "test");
  CommonFlags common;
  common.Register(&p);
  EXPECT_THROW(p.Parse(std::vector<std::string>{"--nope"}), FlagError);
  EXPECT_THROW(p.Parse(std::vector<std::string>{"--id", "-1"}), FlagError);
  EXPECT_THROW(p.Parse(std::vector<std::string>{"--id", "abc"}), FlagError);
  EXPECT_THROW(p.Parse(std::vector<std::string>{"--config"}), FlagError);
}

TEST(CliTest, ExplicitBooleansRepeatsAndSeveralPositionals) {
  FlagParser p("mtq-test", "test");
  bool json = true;
  int64_t n = 0;
  p.AddBool("json", &json, "json");
  p.AddInt("n", &n, "n");
  ASSERT_TRUE(
      p.Parse(std::vector<std::string>{"echo", "--json=false", "--n", "1", "mtq/status", "--n=7"}));
  EXPECT_FALSE(json);
  EXPECT_EQ(n, 7);  // the last one wins
  EXPECT_EQ(p.positional(), (std::vector<std::string>{"echo", "mtq/status"}));
  EXPECT_THROW(p.Parse(std::vector<std::string>{"--n", "1.5"}), FlagError);
  EXPECT_THROW(p.Parse(std::vector<std::string>{"--json=maybe"}), FlagError);
}

TEST(CliTest, HelpListsFlags) {
  FlagParser p("mtq-test", "does things");
  CommonFlags common;
  common.Register(&p);
  const std::string usage = p.Usage();
  for (const char* f : {"--config", "--run-dir", "--id", "--log-level", "--help"}) {
    EXPECT_NE(usage.find(f), std::string::npos) << f;
  }
  EXPECT_FALSE(p.Parse(std::vector<std::string>{"--help"}));
}

}  // namespace
}  // namespace mtq
