// Learner checkpoints: a corrupt (flipped byte) or truncated newest file is
// detected by its CRC and LoadLatest falls back to the previous one; only the
// newest `keep` files are kept; a stray temp file from a kill mid-write is ignored.
#include "rl/checkpointer.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/crc32.h"

namespace mtq::rl {
namespace {

namespace fs = std::filesystem;

class CheckpointerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mtq_ckpt_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static ckpt::Checkpoint Make(uint64_t step) {
    ckpt::Checkpoint c;
    c.set_update_step(step);
    c.set_policy_version(step / 10);
    (*c.mutable_meta())["run_id"] = "ckpt-test";
    (*c.mutable_meta())["pad"] = std::string(2000, static_cast<char>('a' + step % 26));
    return c;
  }
  fs::path dir_;
};

TEST_F(CheckpointerTest, KeepsOnlyTheNewestKeepFiles) {
  Checkpointer ck(dir_.string(), 3);
  for (uint64_t s = 100; s <= 600; s += 100) ck.Save(Make(s));
  const auto files = ck.List();
  ASSERT_EQ(files.size(), 3u);
  EXPECT_NE(files[0].find("ckpt-000000000600.bin"), std::string::npos) << files[0];
  EXPECT_NE(files[2].find("ckpt-000000000400.bin"), std::string::npos) << files[2];
  std::string path;
  auto c = ck.LoadLatest(&path);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->update_step(), 600u);
  EXPECT_EQ(path, files[0]);
  EXPECT_EQ(c->policy_version(), 60u);
  EXPECT_EQ(c->meta().at("pad"), Make(600).meta().at("pad"));  // payload intact
}

TEST_F(CheckpointerTest, FlippedByteFallsBackToPrevious) {
  Checkpointer ck(dir_.string(), 3);
  ck.Save(Make(100));
  const std::string newest = ck.Save(Make(200));
  {
    std::fstream f(newest, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(fs::file_size(newest) / 2));
    char b = 0;
    f.read(&b, 1);
    f.seekp(static_cast<std::streamoff>(fs::file_size(newest) / 2));
    b = static_cast<char>(b ^ 0x5a);
    f.write(&b, 1);
  }
  EXPECT_THROW(Checkpointer::Read(newest), std::runtime_error);
  std::string path;
  auto c = ck.LoadLatest(&path);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->update_step(), 100u);
  EXPECT_NE(path.find("ckpt-000000000100.bin"), std::string::npos) << path;
}

// A diverged learner's state (NaN in a module's weights or Adam moments) is
// refused by Save, and a file holding one (an older writer's) by Read, so
// LoadLatest resumes from the last finite one. The control: the same module
// with finite values saves and reads back.
TEST_F(CheckpointerTest, NonFiniteStateIsNeverWrittenNorResumedFrom) {
  Checkpointer ck(dir_.string(), 3);
  auto with_module = [](uint64_t step, float x, bool in_adam) {
    ckpt::Checkpoint c = Make(step);
    ckpt::Module* m = c.add_module();
    m->set_name("q1");
    nn::Tensor* t = in_adam ? m->mutable_adam()->add_v() : m->mutable_params()->add_tensor();
    t->set_data(std::string(reinterpret_cast<const char*>(&x), sizeof x));
    return c;
  };
  ck.Save(with_module(100, 1.f, false));
  ck.Save(with_module(150, 2.f, true));
  for (const bool in_adam : {false, true}) {
    try {
      ck.Save(with_module(200, NAN, in_adam));
      FAIL() << "a NaN was saved";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("non-finite values in module q1"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(ck.List().size(), 2u);
  // An older writer's file with an infinity: skipped for the previous one.
  const ckpt::Checkpoint bad = with_module(300, INFINITY, false);
  const std::string payload = bad.SerializeAsString();
  ck.Save(Make(300));  // a valid file at the name, then its payload swapped
  {
    const std::string path = ck.List()[0];
    const uint64_t len = payload.size();
    const uint32_t crc = Crc32(payload);
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write("MTQCKPT1", 8);
    f.write(reinterpret_cast<const char*>(&len), sizeof len);
    f.write(reinterpret_cast<const char*>(&crc), sizeof crc);
    f << payload;
  }
  EXPECT_THROW(Checkpointer::Read(ck.List()[0]), std::runtime_error);
  const auto c = ck.LoadLatest();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->update_step(), 150u);
}

TEST_F(CheckpointerTest, TruncatedFallsBackToPrevious) {
  Checkpointer ck(dir_.string(), 3);
  ck.Save(Make(100));
  ck.Save(Make(200));
  const std::string newest = ck.Save(Make(300));
  fs::resize_file(newest, fs::file_size(newest) - 100);
  auto c = ck.LoadLatest();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->update_step(), 200u);
  // Truncated into the header, and a zero-length file: still the previous one.
  fs::resize_file(newest, 10);
  EXPECT_EQ(ck.LoadLatest()->update_step(), 200u);
  fs::resize_file(newest, 0);
  EXPECT_EQ(ck.LoadLatest()->update_step(), 200u);
}

TEST_F(CheckpointerTest, AllCorruptMeansFreshStartAndTempFilesAreIgnored) {
  Checkpointer ck(dir_.string(), 2);
  const std::string a = ck.Save(Make(100));
  std::ofstream(dir_ / "ckpt-000000000900.bin.tmp.12345") << "half written";
  EXPECT_EQ(ck.List().size(), 1u);
  EXPECT_EQ(ck.LoadLatest()->update_step(), 100u);
  std::ofstream(a, std::ios::trunc) << "garbage garbage garbage garbage";
  EXPECT_FALSE(ck.LoadLatest().has_value());
}

// No checkpoint verifies, so the learner starts afresh at step 0 while the
// corrupt files of higher steps are still there: retention must not count
// them, or it deletes each new checkpoint as it is written. A stray file of
// another name is neither listed nor a crash.
TEST_F(CheckpointerTest, AFreshStartBesideCorruptFilesKeepsItsOwnCheckpoints) {
  Checkpointer ck(dir_.string(), 2);
  for (uint64_t step : {4800, 4900, 5000}) {
    std::ofstream(ck.Save(Make(step)), std::ios::trunc) << "flipped to garbage";
  }
  std::ofstream(dir_ / "ckpt-old.bin") << "a user's copy";
  EXPECT_EQ(ck.List().size(), 2u);  // 5000 and 4900: 4800 went by retention
  EXPECT_FALSE(ck.LoadLatest().has_value());
  EXPECT_TRUE(fs::exists(ck.Save(Make(100))));
  EXPECT_EQ(ck.LoadLatest()->update_step(), 100u);
  ck.Save(Make(200));
  ck.Save(Make(300));
  EXPECT_FALSE(fs::exists(dir_ / "ckpt-000000000100.bin"));  // the fresh run's own retention
  EXPECT_EQ(ck.LoadLatest()->update_step(), 300u);
  EXPECT_EQ(ck.List().size(), 4u);  // 5000, 4900 (corrupt, kept), 300, 200
  EXPECT_TRUE(fs::exists(dir_ / "ckpt-old.bin"));
}

}  // namespace
}  // namespace mtq::rl

namespace mtq::rl {
namespace {

// The shipped prior checkpoint was checksummed by an earlier build.
TEST(ShippedPriorTest, CheckpointWrittenByAnEarlierBuildVerifies) {
  const ckpt::Checkpoint c =
      Checkpointer::Read(std::string(MTQ_REPO_ROOT) + "/deploy/prior/checkpoint.bin");
  EXPECT_GT(c.update_step(), 0u);
}

}  // namespace
}  // namespace mtq::rl
