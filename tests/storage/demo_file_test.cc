#include "storage/demo_file.h"

#include <filesystem>

#include <gtest/gtest.h>

namespace mtq::storage {
namespace {

TEST(DemoFileTest, RecordsOnceThenKeepsTheFile) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("mtq_demo_file_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "demos.mtqd").string();
  tasks::TaskOptions topt;
  topt.layout = tasks::LayoutKind::kMetaWorld;
  topt.max_episode_steps = 100;
  tasks::DemoOptions d;
  d.episodes = 2;
  const auto first = EnsureDemoFile(path, {"drawer-close", "button-press-topdown"}, topt, d);
  EXPECT_TRUE(first.recorded);
  EXPECT_EQ(first.transitions, 2 * 2 * 100);
  ASSERT_EQ(first.per_task.size(), 2u);
  const Dataset ds = ReadDataset(path);
  EXPECT_EQ(ds.data.size, 400);
  EXPECT_EQ(ds.meta.at("source"), "demonstrations");
  EXPECT_EQ(ds.meta.at("layout"), "metaworld");
  EXPECT_EQ(ds.data.task.front(), tasks::TaskId("drawer-close"));
  EXPECT_EQ(ds.data.task.back(), tasks::TaskId("button-press-topdown"));
  // a restart keeps what was recorded, whatever the options say now
  d.episodes = 5;
  const auto again = EnsureDemoFile(path, {"drawer-close"}, topt, d);
  EXPECT_FALSE(again.recorded);
  EXPECT_EQ(ReadDataset(path).data.size, 400);
  // a file that is not a dataset is an error, not silently replaced
  std::filesystem::resize_file(path, 3);
  EXPECT_THROW(EnsureDemoFile(path, {"drawer-close"}, topt, d), DatasetError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mtq::storage
