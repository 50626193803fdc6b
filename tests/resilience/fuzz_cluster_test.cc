// Hostile samples on every topic against a running cluster (replay, learner,
// actor, discriminator): an in-test DDS participant publishes thousands of
// malformed samples; every process survives, keeps working, and the drop
// counters in `launch/mtq status --json` account for what reached each reader.
#include <signal.h>
#include <stdlib.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "core/batch.h"
#include "core/crc32.h"
#include "core/dds.h"
#include "core/wire_codec.h"
#include "tests/common/cluster.h"

namespace mtq::testing {
namespace {

constexpr int kRounds = 150;
constexpr const char* kRun = "res-fuzz";

// A batch of n transitions with the right sizes and finite values.
wire::TransitionBatch GoodBatch(std::mt19937& rng, uint32_t n, uint64_t first_seq) {
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  wire::TransitionBatch w;
  w.first_transition_seq(first_seq);
  w.count(n);
  w.obs_dim(kObsDim);
  w.act_dim(kActDim);
  for (uint32_t i = 0; i < n; ++i) {
    w.task().push_back(0);
    w.reward().push_back(u(rng));
    w.terminal().push_back(0);
    for (int k = 0; k < kObsDim; ++k) w.obs().push_back(u(rng)), w.next_obs().push_back(u(rng));
    for (int k = 0; k < kActDim; ++k) w.action().push_back(u(rng));
  }
  return w;
}

class FuzzClusterTest : public ClusterTest {
 protected:
  template <typename W, typename T>
  void Send(W& writer, T& sample, uint64_t* sent) {
    for (int i = 0; i < 50 && !writer.Write(sample); ++i) {
    }  // KEEP_ALL: a full history blocks up to 1 s, then try again
    ++*sent;
  }
};

TEST_F(FuzzClusterTest, EveryProcessSurvivesAndCountsTheDrops) {
  // A light rate limit (one sampled item per insert: 100-250 learner updates/s
  // here, far below what it could do, so inserts never wait on it). Unlimited,
  // the learner asked for thousands of batches a second (the discriminator,
  // whose requests the limiter does not hold, still does), and since every reply
  // reaches every reply reader, the receive threads fell behind and overflowed
  // the KEEP_LAST 64 reply history: fuzz replies were lost before anyone could
  // count them.
  WriteConfig(kRun, 21, TinyFourRoleCluster("samples_per_insert: 1 error_buffer: 2000", 1000));
  Up();
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "actor", "policy_version") >= 3 &&
               Counter(j, "discriminator", "updates") > 0;
      },
      60);
  ASSERT_GE(CounterOf(json, "actor", "policy_version"), 3) << json;
  const std::string before = json;

  ::setenv("MTQ_ROOT", kRoot.c_str(), 1);
  config::DdsConfig dcfg;
  dcfg.set_domain_id(static_cast<uint32_t>(domain_));
  dcfg.set_profiles_file(kRoot + "/deploy/dds_profiles.xml");
  dds::Participant p(dcfg);
  dds::Writer<wire::TransitionBatchPubSubType> transitions(p, dds::kTransitionsTopic,
                                                           "transitions_writer");
  dds::Writer<wire::WeightsPubSubType> policy(p, dds::kPolicyTopic, "policy_writer");
  dds::Writer<wire::WeightsPubSubType> disc(p, dds::kDiscriminatorTopic, "discriminator_writer");
  dds::Writer<wire::SampleRequestPubSubType> requests(p, dds::kSampleRequestTopic,
                                                      "sample_request_writer");
  dds::Writer<wire::SampleReplyPubSubType> replies(p, dds::kSampleReplyTopic,
                                                   "sample_reply_writer");
  dds::Writer<wire::ControlPubSubType> control(p, dds::kControlTopic, "control_writer");
  dds::Writer<wire::StatusPubSubType> status(p, dds::kStatusTopic, "status_writer");
  dds::Writer<wire::MetricPubSubType> metrics(p, dds::kMetricsTopic, "metrics_writer");
  const auto t = std::chrono::seconds(10);
  ASSERT_TRUE(transitions.WaitForMatch(1, t));  // replay
  ASSERT_TRUE(policy.WaitForMatch(1, t));       // actor
  ASSERT_TRUE(requests.WaitForMatch(1, t));     // replay
  ASSERT_TRUE(replies.WaitForMatch(3, t));      // learner + the discriminator's two clients
  ASSERT_TRUE(control.WaitForMatch(2, t));      // replay + actor

  const dds::Identity me{kRun, "actor", 900};
  const dds::Identity foreign{"someone-else", "actor", 901};
  std::mt19937 rng(6);
  std::uniform_int_distribution<int> byte(0, 255);
  uint64_t seq = 0, tseq = 1000000, sent_t = 0, sent_w = 0, sent_req = 0, sent_rep = 0, sent_c = 0,
           sent_other = 0;
  wire::TransitionBatch last_good;
  nn::NetParams params;
  params.set_kind("actor");
  params.add_tensor()->set_name("w");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  nn::NetParams nan_params = params;
  nan_params.mutable_tensor(0)->set_data(std::string(reinterpret_cast<const char*>(&nan), 4));

  // Junk statuses while someone reads `mtq status`: it must still parse.
  std::atomic<bool> junk_on{true};
  std::thread junk([&] {
    uint64_t s = 0;
    while (junk_on.load()) {
      for (int k = 0; k < 4; ++k) {
        wire::Status st;
        dds::FillHeader(k == 0 ? foreign : dds::Identity{kRun, k == 1 ? "fuzz" : "", 7}, ++s, 0,
                        &st.header());
        st.state("running");
        st.pid(k == 3 ? -1 : 4242);
        st.counters_json(k == 1 ? "{\"a\": [1, 2, {\"b\": }" : k == 2 ? "not json" : "}{");
        if (k == 3) st.header().role(std::string(1000, 'r'));
        status.Write(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  for (int round = 0; round < kRounds; ++round) {
    // ---- transitions (KEEP_ALL: each reaches the replay server) ----
    {
      wire::TransitionBatch good = GoodBatch(rng, 2, tseq);
      tseq += 2;
      dds::FillHeader(me, ++seq, 0, &good.header());
      transitions.Write(good);  // valid: stored (not counted as malformed)
      wire::TransitionBatch w = good;
      dds::FillHeader(me, ++seq, 0, &w.header());
      Send(transitions, w, &sent_t);  // duplicate (same first seq)
      w = GoodBatch(rng, 2, tseq - 40);
      dds::FillHeader(me, ++seq, 0, &w.header());
      Send(transitions, w, &sent_t);  // out of order: below the high-water mark
      w = GoodBatch(rng, 2, tseq);
      dds::FillHeader(foreign, ++seq, 0, &w.header());
      Send(transitions, w, &sent_t);  // foreign run
      dds::FillHeader(dds::Identity{kRun, "learner", 0}, ++seq, 0, &w.header());
      Send(transitions, w, &sent_t);  // wrong role
      dds::FillHeader(me, ++seq, 0, &w.header());
      w.count(0);
      Send(transitions, w, &sent_t);  // absurd length
      w.count(4000000000u);
      Send(transitions, w, &sent_t);  // absurd length
      w = GoodBatch(rng, 2, tseq);
      dds::FillHeader(me, ++seq, 0, &w.header());
      w.obs_dim(kObsDim + 1 + round % 5);
      Send(transitions, w, &sent_t);  // wrong dims
      w = GoodBatch(rng, 2, tseq);
      dds::FillHeader(me, ++seq, 0, &w.header());
      w.action().resize(byte(rng));
      Send(transitions, w, &sent_t);  // sizes disagree with count
      w = GoodBatch(rng, 2, tseq);
      dds::FillHeader(me, ++seq, 0, &w.header());
      (round % 2 ? w.obs()[3] : w.reward()[1]) = round % 4 == 3 ? 3e30f
                                                 : round % 3
                                                     ? nan
                                                     : std::numeric_limits<float>::infinity();
      Send(transitions, w, &sent_t);  // non-finite or beyond any real value
      tseq += 2;
      w = GoodBatch(rng, 2, tseq);
      dds::FillHeader(me, ++seq, 0, &w.header());
      w.task()[round % 2] = round % 2 ? 99 : -3;
      Send(transitions, w, &sent_t);  // unknown task
      tseq += 2;
    }
    // ---- policy weights (actor) ----
    {
      wire::Weights w;
      dds::FillHeader(dds::Identity{kRun, "learner", 0}, ++seq, 1, &w.header());
      PackWeights(params, "actor", 1, &w);  // parses, but stale
      Send(policy, w, &sent_w);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // KEEP_LAST 1 readers
      w.crc32(w.crc32() ^ 1u);
      w.version(1u << 30);
      Send(policy, w, &sent_w);  // bad crc
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      std::vector<uint8_t> garbage(1 + byte(rng) * 4);
      for (auto& b : garbage) b = static_cast<uint8_t>(byte(rng));
      w.payload().assign(garbage.begin(), garbage.end());
      w.crc32(Crc32(w.payload().data(), w.payload().size()));
      Send(policy, w, &sent_w);  // garbage payload, right crc (unparsable or bad params)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      w.payload().clear();
      Send(policy, w, &sent_w);  // empty payload
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      PackWeights(params, "discriminator", 1u << 30, &w);
      Send(policy, w, &sent_w);  // wrong kind
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      dds::FillHeader(foreign, ++seq, 1, &w.header());
      Send(policy, w, &sent_w);  // foreign run
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      PackWeights(params, "actor", std::numeric_limits<uint64_t>::max(), &w);
      dds::FillHeader(dds::Identity{kRun, "learner", 0}, ++seq, 1, &w.header());
      Send(policy, w, &sent_w);  // implausible version: would lock out every real one
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      PackWeights(nan_params, "actor", 1u << 30, &w);
      Send(policy, w, &sent_w);  // non-finite weights
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      w.payload().assign(garbage.begin(), garbage.end());
      disc.Write(w);  // nobody in this cluster reads the discriminator topic
      ++sent_other;
    }
    // ---- sample requests (replay) ----
    {
      wire::SampleRequest r;
      dds::FillHeader(me, ++seq, 0, &r.header());
      r.request_id(round);
      r.table("online");
      r.task(-1);
      r.batch_size(0);
      Send(requests, r, &sent_req);
      r.batch_size(1000000000u);
      Send(requests, r, &sent_req);
      r.batch_size(32);
      r.table(round % 2 ? "bogus" : std::string(300, 'x'));
      Send(requests, r, &sent_req);
      r.table("online");
      r.task(99);
      Send(requests, r, &sent_req);
      r.task(-7);
      Send(requests, r, &sent_req);
      r.task(-1);
      r.demo_count(2147483648u + round);  // more demo rows than the batch: never servable
      Send(requests, r, &sent_req);
      r.demo_count(0);
      dds::FillHeader(foreign, ++seq, 0, &r.header());
      Send(requests, r, &sent_req);
    }
    // ---- replies addressed to the learner and the discriminator ----
    for (const char* role : {"learner", "discriminator"}) {
      wire::SampleReply r;
      r.requester_role(role);
      r.requester_id(0);
      r.request_id(1 + round % 20);  // may match a request in flight: must still be checked
      dds::FillHeader(dds::Identity{kRun, "replay", 0}, ++seq, 0, &r.header());
      r.batch() = GoodBatch(rng, 32, 0);
      r.batch().obs().resize(31 * kObsDim);
      Send(replies, r, &sent_rep);  // wrong dims
      r.batch() = GoodBatch(rng, 32, 0);
      r.batch().count(0);
      Send(replies, r, &sent_rep);  // absurd length
      r.batch() = GoodBatch(rng, 32, 0);
      r.batch().reward()[5] = round % 2 ? nan : -1e30f;
      Send(replies, r, &sent_rep);  // non-finite or beyond any real value
      r.batch() = GoodBatch(rng, 32, 0);
      r.batch().task()[7] = 99;
      Send(replies, r, &sent_rep);  // unknown task
      r.batch() = GoodBatch(rng, 32, 0);
      r.prior_q().assign(3, 0.f);
      Send(replies, r, &sent_rep);  // prior_q size
      r.prior_q().clear();
      r.request_id(1000000000000ull + round);
      Send(replies, r, &sent_rep);  // not asked for
      r.request_id((0x42ull << 56) | round);
      Send(replies, r, &sent_rep);  // the id of a client the process does not have
      r.request_id(1000000000000ull + round);
      dds::FillHeader(foreign, ++seq, 0, &r.header());
      Send(replies, r, &sent_rep);  // foreign run
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // let the reply readers drain
    // ---- control (replay, actor; learner and discriminator do not read it) ----
    {
      wire::Control c;
      dds::FillHeader(me, ++seq, 0, &c.header());
      c.target("*");
      c.command("self_destruct_" + std::to_string(round % 7));
      Send(control, c, &sent_c);  // unknown command, everyone
      c.target("replay");
      c.command("");
      Send(control, c, &sent_c);  // unknown command, replay
      dds::FillHeader(foreign, ++seq, 0, &c.header());
      c.target("*");
      c.command("stop");
      Send(control, c, &sent_c);  // a foreign run's stop
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    // ---- metrics junk ----
    {
      wire::Metric m;
      dds::FillHeader(me, ++seq, 0, &m.header());
      m.name(std::string(byte(rng), 'm'));
      m.json("{{{");
      metrics.Write(m);
      ++sent_other;
    }
  }
  // `mtq status` while junk statuses are on the wire: still valid JSON with every real row.
  json = Status();
  junk_on = false;
  junk.join();
  for (const char* role : {"replay", "learner", "actor", "discriminator"}) {
    EXPECT_FALSE(Row(json, role).empty()) << role << " missing from status under junk: " << json;
  }
  const uint64_t per_round_t = 10, per_round_w = 8, per_round_req = 7, per_round_rep_each = 8;
  ASSERT_EQ(sent_t, per_round_t * kRounds);
  ASSERT_EQ(sent_w, per_round_w * kRounds);
  ASSERT_EQ(sent_req, per_round_req * kRounds);
  ASSERT_EQ(sent_rep, 2 * per_round_rep_each * kRounds);
  std::printf(
      "fuzz: sent %llu transitions, %llu weights, %llu requests, %llu replies, %llu control, "
      "%llu other malformed samples\n",
      (unsigned long long)sent_t, (unsigned long long)sent_w, (unsigned long long)sent_req,
      (unsigned long long)sent_rep, (unsigned long long)sent_c, (unsigned long long)sent_other);

  // Replay: transitions are KEEP_ALL, so every malformed batch reached it;
  // requests and control are KEEP_LAST 64/32 with a fast listener.
  const int64_t replay_expect = static_cast<int64_t>(sent_t + sent_req + 2 * kRounds + kRounds);
  // The drop counts before the fuzz (failing form: they must be there), and
  // the lenient sums of the wait below (a status not in yet is "not yet");
  // the checks after it read the failing form again.
  const int64_t replay0 =
      TotalOf(before, "replay", "dropped") + TotalOf(before, "replay", "store_dropped");
  const int64_t learner0 = TotalOf(before, "learner", "dropped");
  // The discriminator's two clients split the request ids: the fuzz ids reach its first (prior).
  const int64_t disc0 = TotalOf(before, "discriminator", "dropped_prior") +
                        TotalOf(before, "discriminator", "dropped_online");
  const int64_t reply_expect = static_cast<int64_t>(per_round_rep_each * kRounds);
  const int64_t reply_floor = reply_expect * 3 / 4;
  // Each process publishes its counters every 500 ms, a busy one later: wait
  // until every role's status has caught up with the fuzz (the last rounds
  // were sent well inside one status period), not just the replay server's.
  json = WaitFor(
      [&](const std::string& j) {
        return SumOf(j, "replay", "dropped") + SumOf(j, "replay", "store_dropped") - replay0 >=
                   replay_expect &&
               SumOf(j, "learner", "dropped") - learner0 >= reply_floor &&
               SumOf(j, "discriminator", "dropped_prior") +
                       SumOf(j, "discriminator", "dropped_online") - disc0 >=
                   reply_floor;
      },
      30);
  std::printf("status after the fuzz: %s\n", json.c_str());
  EXPECT_GE(TotalOf(json, "replay", "dropped") + TotalOf(json, "replay", "store_dropped") - replay0,
            replay_expect)
      << json;
  EXPECT_GE(TotalOf(json, "replay", "store_dropped") - TotalOf(before, "replay", "store_dropped"),
            4 * kRounds * 95 / 100)
      << json;  // dup, out-of-order, non-finite, task: counted per batch
  for (const char* kind :
       {"foreign_run", "wrong_role", "absurd_length", "wrong_dims", "unknown_table", "unknown_task",
        "bad_demo_count", "unknown_command", "non_finite", "implausible_value", "duplicates"}) {
    EXPECT_GT(CounterOf(json, "replay", kind), 0) << kind << ": " << json;
  }
  // Actor: weights on a KEEP_LAST 1 reader (paced), control.
  const int64_t actor_drops =
      TotalOf(json, "actor", "dropped") - TotalOf(before, "actor", "dropped");
  EXPECT_GE(actor_drops, static_cast<int64_t>(sent_w * 9 / 10 + 2 * kRounds * 9 / 10)) << json;
  EXPECT_LE(actor_drops, static_cast<int64_t>(sent_w + 2 * kRounds)) << json;
  for (const char* kind : {"stale_version", "bad_crc", "absurd_length", "wrong_kind", "foreign_run",
                           "unknown_command", "implausible_version", "non_finite"}) {
    EXPECT_GT(CounterOf(json, "actor", kind), 0) << kind << ": " << json;
  }
  // One of the two, whichever the malformed weights met first: the other
  // kind is listed only once counted (value_or), the row must be there.
  EXPECT_FALSE(Row(json, "actor").empty()) << json;
  EXPECT_GT(FindCounter(json, "actor", "unparsable").value_or(0) +
                FindCounter(json, "actor", "bad_params").value_or(0),
            0)
      << json;
  // Learner and discriminator: replies addressed to them. Replies go to every
  // reply reader (no content filter), so the real traffic of the other
  // requesters passes through each one's KEEP_LAST 64 history too; under load a
  // few rounds are overwritten there before the listener sees them (seen: 85 to
  // 100 % counted). A lost reply is never a crash and never a miscount; each
  // kind must still show up below.
  const int64_t learner_drops = TotalOf(json, "learner", "dropped") - learner0;
  EXPECT_GE(learner_drops, reply_floor) << json;
  for (const char* kind : {"wrong_dims", "absurd_length", "non_finite", "implausible_value",
                           "unknown_task", "unexpected_reply", "foreign_run"}) {
    EXPECT_GT(CounterOf(json, "learner", kind), 0) << kind << ": " << json;
  }
  const int64_t disc_drops = TotalOf(json, "discriminator", "dropped_prior") +
                             TotalOf(json, "discriminator", "dropped_online") - disc0;
  EXPECT_GE(disc_drops, reply_floor) << json;

  // Everyone is alive and still working: updates continue (the replay's
  // unlimited queue, which the discriminator draws from, too), real policies
  // still reach the actor.
  const int64_t steps = CounterOf(json, "learner", "update_step");
  const int64_t version = CounterOf(json, "actor", "policy_version");
  const int64_t disc_updates = CounterOf(json, "discriminator", "updates");
  json = WaitFor(
      [&](const std::string& j) {
        return Counter(j, "learner", "update_step") > steps + 20 &&
               Counter(j, "actor", "policy_version") > version &&
               Counter(j, "discriminator", "updates") > disc_updates + 5;
      },
      30);
  EXPECT_GT(CounterOf(json, "discriminator", "updates"), disc_updates + 5) << json;
  EXPECT_GT(CounterOf(json, "learner", "update_step"), steps + 20) << json;
  EXPECT_GT(CounterOf(json, "actor", "policy_version"), version) << json;
  EXPECT_LT(CounterOf(json, "actor", "policy_version"), 1 << 30)
      << "a hostile version was accepted";
  // And the launcher lists each as alive.
  const std::string listed = Status();
  for (const char* role : {"replay", "learner", "actor", "discriminator"}) {
    EXPECT_TRUE(ProcessRunning(CounterOf(json, role, "pid"))) << role << " died: " << json;
    EXPECT_NE(Row(listed, role).find("\"alive\": true"), std::string::npos)
        << role << ": " << listed;
  }
}

}  // namespace
}  // namespace mtq::testing
