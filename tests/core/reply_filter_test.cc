// The reply topic's requester filter: the CDR peek itself, and two
// participants in this process where each filtered reader receives only the
// replies addressed to it (an unfiltered reader sees them all).
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <mutex>

#include <gtest/gtest.h>

#include "core/dds.h"
#include "core/wire_codec.h"
#include "tests/common/subprocess.h"

namespace mtq {
namespace {

wire::SampleReply Reply(const std::string& role, uint32_t id, uint64_t request) {
  wire::SampleReply r;
  dds::FillHeader({"filter-test", "replay", 0}, request, 0, &r.header());
  r.requester_role(role);
  r.requester_id(id);
  r.request_id(request);
  r.batch().count(1);
  r.batch().obs().assign(39, 0.5f);
  return r;
}

TEST(RunFilterTest, OtherRunsAreCountedAndDropped) {
  DropTally drops("test");
  wire::MsgHeader h;
  h.run_id("run-a");
  EXPECT_TRUE(OfRun(h, "run-a", &drops));
  EXPECT_EQ(drops.Total(), 0u);
  h.run_id("run-b");
  EXPECT_FALSE(OfRun(h, "run-a", &drops));
  h.run_id("");
  EXPECT_FALSE(OfRun(h, "run-a", &drops));
  EXPECT_EQ(drops.Snapshot().at("foreign_run"), 2u);
}

TEST(ReplyFilterTest, PeeksTheAddressFromTheCdr) {
  wire::SampleReplyPubSubType type;
  wire::SampleReply r = Reply("learner", 3, 7);
  eprosima::fastrtps::rtps::SerializedPayload_t p(type.getSerializedSizeProvider(&r)());
  ASSERT_TRUE(type.serialize(&r, &p));
  EXPECT_TRUE(dds::ReplyIsFor(p, {"learner", 3}));
  EXPECT_FALSE(dds::ReplyIsFor(p, {"learner", 4}));
  EXPECT_FALSE(dds::ReplyIsFor(p, {"discriminator", 3}));
  // Undecodable (cut inside the role string): passed on for the type support to reject.
  p.length = 30;
  EXPECT_TRUE(dds::ReplyIsFor(p, {"discriminator", 3}));
}

TEST(ReplyFilterTest, EachReaderGetsOnlyItsOwnReplies) {
  ::setenv("MTQ_ROOT", MTQ_REPO_ROOT, 1);
  config::DdsConfig cfg;
  cfg.set_domain_id(static_cast<uint32_t>(testing::UniqueDomain(31)));
  cfg.set_profiles_file(std::string(MTQ_REPO_ROOT) + "/deploy/dds_profiles.xml");
  dds::Participant server(cfg), clients(cfg);
  dds::Writer<wire::SampleReplyPubSubType> writer(server, dds::kSampleReplyTopic,
                                                  "sample_reply_writer");

  std::mutex mu;
  std::map<std::string, std::vector<uint64_t>> got;
  auto reader = [&](const std::string& name, const dds::RequesterAddress* to) {
    return std::make_unique<dds::Reader<wire::SampleReplyPubSubType>>(
        clients, dds::kSampleReplyTopic, "sample_reply_reader",
        [&, name](wire::SampleReply& r, const dds::fdds::SampleInfo&) {
          if (r.header().run_id() != "filter-test") return;  // a cluster test's, on a shared domain
          std::lock_guard<std::mutex> lock(mu);
          got[name].push_back(r.request_id());
        },
        to);
  };
  const dds::RequesterAddress learner{"learner", 0}, disc{"discriminator", 0};
  auto a = reader("learner", &learner);
  auto b = reader("discriminator", &disc);
  auto all = reader("all", nullptr);
  ASSERT_TRUE(writer.WaitForMatch(3, std::chrono::seconds(10)));

  uint64_t request = 0;
  for (int i = 0; i < 5; ++i) {
    auto r = Reply("learner", 0, ++request);
    ASSERT_TRUE(writer.Write(r));
  }
  for (int i = 0; i < 3; ++i) {
    auto r = Reply("discriminator", 0, ++request);
    ASSERT_TRUE(writer.Write(r));
  }
  for (int i = 0; i < 2; ++i) {
    auto r = Reply("learner", 1, ++request);
    ASSERT_TRUE(writer.Write(r));
  }
  writer.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  for (int i = 0; i < 200; ++i) {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (got["all"].size() >= 10 && got["learner"].size() >= 5 && got["discriminator"].size() >= 3)
        break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // room for a wrong extra one
  std::lock_guard<std::mutex> lock(mu);
  EXPECT_EQ(got["learner"], (std::vector<uint64_t>{1, 2, 3, 4, 5}));
  EXPECT_EQ(got["discriminator"], (std::vector<uint64_t>{6, 7, 8}));
  EXPECT_EQ(got["all"].size(), 10u);
}

}  // namespace
}  // namespace mtq
