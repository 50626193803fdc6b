// PathInsideRunDir: a path from the network names a file inside the run
// folder or nothing.
#include "core/run_path.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

TEST(RunPath, InsideIsResolvedOutsideIsRefusedWithTheReason) {
  const fs::path base = fs::temp_directory_path() / ("mtq_runpath_" + std::to_string(getpid()));
  fs::remove_all(base);
  const fs::path run = base / "run", other = base / "run-other";
  fs::create_directories(run / "data");
  fs::create_directories(other);
  fs::create_directory_symlink(other, run / "link");
  std::string why;
  // Inside: relative, absolute, not yet existing folders.
  EXPECT_EQ(mtq::PathInsideRunDir(run.string(), "data/prior.mtqd", &why),
            (run / "data/prior.mtqd").string());
  EXPECT_EQ(mtq::PathInsideRunDir(run.string(), (run / "data/x.mtqd").string(), &why),
            (run / "data/x.mtqd").string());
  EXPECT_EQ(mtq::PathInsideRunDir(run.string(), "new/dir/x", &why), (run / "new/dir/x").string());
  // Outside, each with its reason.
  const auto refused = [&](const std::string& p) {
    why.clear();
    const std::string r = mtq::PathInsideRunDir(run.string(), p, &why);
    return r.empty() ? why : "accepted as " + r;
  };
  EXPECT_EQ(refused(""), "empty path");
  EXPECT_EQ(refused("../run-other/x"), "'..' in the path");
  EXPECT_EQ(refused("data/../../x"), "'..' in the path");
  EXPECT_NE(refused("/etc/cron.d/x").find("outside the run folder"), std::string::npos);
  EXPECT_NE(refused((other / "x").string()).find("outside the run folder"), std::string::npos);
  EXPECT_NE(refused("link/x").find("through a symbolic link"), std::string::npos);
  EXPECT_NE(refused(run.string()).find("outside the run folder"), std::string::npos);
  EXPECT_NE(refused("/").find("outside"), std::string::npos);
  fs::remove_all(base);
}

// An export goes to <run>/data/*.mtqd only: the WAL, cluster.json,
// checkpoints and identities are inside the run folder but no export's
// place; data/ itself a link (to checkpoints/, say) is refused too.
TEST(RunPath, AnExportGoesToTheExportsFolderOnly) {
  const fs::path base = fs::temp_directory_path() / ("mtq_exportpath_" + std::to_string(getpid()));
  fs::remove_all(base);
  const fs::path run = base / "run";
  fs::create_directories(run / "data");
  fs::create_directories(run / "checkpoints");
  std::string why;
  EXPECT_EQ(mtq::ExportPathInRunDir(run.string(), "data/prior.mtqd", &why),
            (run / "data/prior.mtqd").string());
  EXPECT_EQ(mtq::ExportPathInRunDir(run.string(), (run / "data/sub/x.mtqd").string(), &why),
            (run / "data/sub/x.mtqd").string());
  const auto refused = [&](const std::string& r, const std::string& p) {
    why.clear();
    const std::string out = mtq::ExportPathInRunDir(r, p, &why);
    return out.empty() ? why : "accepted as " + out;
  };
  const std::string r = run.string();
  EXPECT_NE(refused(r, "cluster.json").find("not in the exports folder"), std::string::npos);
  EXPECT_NE(refused(r, "replay_wal/00000001.wal").find("not in the exports folder"),
            std::string::npos);
  EXPECT_NE(refused(r, "checkpoints/ckpt-000000000100.bin").find("not in the exports folder"),
            std::string::npos);
  EXPECT_NE(refused(r, "data.mtqd").find("not in the exports folder"), std::string::npos);
  EXPECT_EQ(refused(r, "data/prior.bin"), "an export's name ends in .mtqd");
  EXPECT_NE(refused(r, "../x/data/p.mtqd").find("'..'"), std::string::npos);
  const fs::path linked = base / "linked";
  fs::create_directories(linked / "checkpoints");
  fs::create_directory_symlink(linked / "checkpoints", linked / "data");
  EXPECT_NE(refused(linked.string(), "data/p.mtqd").find("is a symbolic link"), std::string::npos);
  fs::remove_all(base);
}
