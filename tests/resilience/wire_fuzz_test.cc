// A seeded mutation fuzzer for every wire decoder and topic handler, in
// process: a valid sample of each topic is serialised as Fast DDS puts it on
// the wire (CDR), its bytes mutated (bit flips, runs of random bytes, length
// words set to huge values, truncation, appended junk), decoded by the
// topic's type as a reader would, and the decoded sample handed to what the
// receiving process does with it (the replay store's insert, the replay's
// request check, the sample client's reply check, the actor's policy slot,
// the learner's discriminator import, a control command's target and path,
// the status monitor's row check and printing). Nothing may crash or throw
// out of a handler; the unmutated sample is accepted (the control) and
// mutated ones are refused as well as accepted. MTQ_FUZZ_SECONDS (default
// 0.5) is each target's time: bench/fuzz.sh runs the same for longer.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include "acting/policy_slot.h"
#include "core/crc32.h"
#include "core/drop_tally.h"
#include "core/run_path.h"
#include "core/sample_client.h"
#include "core/wire_codec.h"
#include "idl/mtq_wirePubSubTypes.h"
#include "replay_server/replay_store.h"
#include "replay_server/request_check.h"
#include "rl/qwale.h"
#include "rl/sac.h"
#include "tests/common/batches.h"
#include "tools/status_monitor.h"

namespace mtq {
namespace {

using Bytes = std::vector<uint8_t>;
constexpr char kRun[] = "fuzz";

double FuzzSeconds() {
  const char* s = std::getenv("MTQ_FUZZ_SECONDS");
  return s != nullptr ? std::atof(s) : 0.5;
}

// One mutation of `in`: what a hostile or broken sender could put on the wire.
Bytes Mutate(const Bytes& in, std::mt19937_64& rng) {
  Bytes b = in;
  auto pick = [&](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>(rng() % n); };
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits && !b.empty(); ++e) {
    switch (rng() % 6) {
      case 0:  // a bit
        b[pick(b.size())] ^= static_cast<uint8_t>(1u << (rng() % 8));
        break;
      case 1:  // a run of random bytes
        for (size_t i = pick(b.size()), n = 1 + pick(16); n > 0 && i < b.size(); --n, ++i)
          b[i] = static_cast<uint8_t>(rng());
        break;
      case 2: {  // a length or count word made huge (CDR aligns them to 4)
        const size_t i = pick(b.size() / 4) * 4;
        const uint32_t v[] = {0xffffffffu, 0x7fffffffu, 0x80000000u, 1u << 20, 0u};
        const uint32_t word = v[rng() % 5];
        if (i + 4 <= b.size()) std::memcpy(&b[i], &word, 4);
        break;
      }
      case 3:  // truncated
        b.resize(pick(b.size()));
        break;
      case 4:  // junk appended
        for (size_t n = 1 + pick(64); n > 0; --n) b.push_back(static_cast<uint8_t>(rng()));
        break;
      default:  // a float made NaN, infinite or huge
        if (b.size() >= 8) {
          const float v[] = {NAN, INFINITY, -3e38f, 1e30f};
          const size_t i = 4 + pick((b.size() - 4) / 4) * 4;
          if (i + 4 <= b.size()) std::memcpy(&b[i], &v[rng() % 4], 4);
        }
    }
  }
  return b;
}

struct FuzzStats {
  uint64_t runs = 0, undecodable = 0, refused = 0, accepted = 0;
  bool control_accepted = false;
};

// Fuzzes `seed` of topic type PubSub for FuzzSeconds(): each mutation decoded
// as a reader would (a decode the type refuses, or a fastcdr exception, is a
// sample the reader drops) and handed to `handle` (true: accepted). A handler
// that throws fails the test.
template <class PubSub, class Sample>
FuzzStats Fuzz(const char* what, const Sample& seed, const std::function<bool(Sample&)>& handle,
               uint64_t rng_seed) {
  PubSub type;
  Sample copy = seed;
  eprosima::fastrtps::rtps::SerializedPayload_t out(type.getSerializedSizeProvider(&copy)());
  EXPECT_TRUE(type.serialize(&copy, &out)) << what;
  const Bytes wire(out.data, out.data + out.length);
  FuzzStats st;
  std::mt19937_64 rng(rng_seed);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(FuzzSeconds());
  for (bool first = true; first || std::chrono::steady_clock::now() < deadline; first = false) {
    const Bytes b = first ? wire : Mutate(wire, rng);
    eprosima::fastrtps::rtps::SerializedPayload_t in(static_cast<uint32_t>(b.size() + 8));
    std::memcpy(in.data, b.data(), b.size());
    in.length = static_cast<uint32_t>(b.size());
    Sample s;
    ++st.runs;
    bool decoded = false;
    try {
      decoded = type.deserialize(&in, &s);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      decoded = false;  // Fast DDS's reader drops what its type cannot decode
    }
    if (!decoded) {
      ++st.undecodable;
      continue;
    }
    bool ok = false;
    try {
      ok = handle(s);
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": the handler threw on run " << st.runs << ": " << e.what();
      return st;
    }
    (ok ? st.accepted : st.refused)++;
    if (first) st.control_accepted = ok;
  }
  std::printf(
      "fuzz: {\"target\": \"%s\", \"seconds\": %.2f, \"runs\": %llu, \"undecodable\": "
      "%llu, \"refused\": %llu, \"accepted\": %llu}\n",
      what, FuzzSeconds(), static_cast<unsigned long long>(st.runs),
      static_cast<unsigned long long>(st.undecodable), static_cast<unsigned long long>(st.refused),
      static_cast<unsigned long long>(st.accepted));
  EXPECT_TRUE(st.control_accepted) << what << ": the unmutated sample was refused";
  EXPECT_GT(st.refused + st.undecodable, 0u) << what << ": no mutation was refused";
  return st;
}

void Header(wire::MsgHeader* h, const std::string& role, uint32_t id) {
  dds::FillHeader(dds::Identity{kRun, role, id}, 1, 0, h);
}

wire::TransitionBatch GoodBatch(uint64_t first_seq) {
  wire::TransitionBatch w;
  BatchToWire(testing::MakeBatch(8, 1, 0.5f), first_seq, &w);
  Header(&w.header(), "actor", 0);
  return w;
}

TEST(WireFuzz, TransitionsIntoTheReplayStore) {
  replay::ReplayStore::Options o;
  o.num_tasks = 7;
  o.capacity_per_task = 1000;
  o.max_batch = 64;
  replay::ReplayStore store(o);
  DropTally drops("fuzz");
  uint64_t seq = 0;
  Fuzz<wire::TransitionBatchPubSubType, wire::TransitionBatch>(
      "transitions", GoodBatch(0),
      [&](wire::TransitionBatch& w) {
        if (!OfRun(w.header(), kRun, &drops)) return false;
        Batch b;
        std::string kind, detail;
        if (!BatchFromWire(w, &b, &kind, &detail)) return false;
        // Each run at new seqs (else all but the first are duplicates).
        const auto r = store.Insert(w.header().sender_id() % 4, seq, b);
        seq += static_cast<uint64_t>(std::max(b.size, 1));
        return r.accepted > 0;
      },
      1);
  EXPECT_GT(store.stats().inserts, 0u);
}

TEST(WireFuzz, SampleRequestsIntoTheReplaysCheck) {
  wire::SampleRequest r;
  Header(&r.header(), "learner", 0);
  r.request_id(7);
  r.batch_size(256);
  r.table("mixed");
  r.task(-1);
  r.demo_count(64);
  Fuzz<wire::SampleRequestPubSubType, wire::SampleRequest>(
      "sample_request", r,
      [](wire::SampleRequest& s) {
        std::string detail;
        return replay::SampleRequestFault(s, 7, &detail) == nullptr;
      },
      2);
}

TEST(WireFuzz, SampleRepliesIntoTheSampleClientsCheck) {
  wire::SampleReply r;
  Header(&r.header(), "replay", 0);
  r.requester_role("learner");
  r.request_id(3);
  r.batch() = GoodBatch(0);
  r.prior_q().assign(8, 1.5f);
  r.demo_count(2);
  Fuzz<wire::SampleReplyPubSubType, wire::SampleReply>(
      "sample_reply", r,
      [](wire::SampleReply& s) {
        Batch b;
        std::string kind, detail;
        return dds::ReplyToBatch(s, 7, &b, &kind, &detail);
      },
      3);
}

nn::NetParams RealPolicy() {
  config::SacConfig cfg;
  cfg.set_num_tasks(7);
  cfg.set_hidden(32);
  return rl::MtSac(cfg, 1).ExportPolicy();
}

TEST(WireFuzz, PolicyWeightsIntoTheActorsPolicySlot) {
  wire::Weights w;
  PackWeights(RealPolicy(), "actor", 5, &w);
  Header(&w.header(), "learner", 0);
  Fuzz<wire::WeightsPubSubType, wire::Weights>(
      "policy", w,
      [](wire::Weights& s) {
        acting::PolicySlot slot;  // each a fresh actor: no version is stale
        DropTally drops("fuzz");
        return slot.Offer(s, &drops);
      },
      4);
}

// The payload itself mutated with its checksum made to match: what reaches
// the protobuf parser and Policy::FromParams past the CRC.
TEST(WireFuzz, PolicyPayloadsPastTheirChecksum) {
  wire::Weights w;
  PackWeights(RealPolicy(), "actor", 5, &w);
  Header(&w.header(), "learner", 0);
  std::mt19937_64 rng(5);
  Fuzz<wire::WeightsPubSubType, wire::Weights>(
      "policy_payload", w,
      [&, first = true](wire::Weights& s) mutable {
        if (!first) {
          const Bytes b = Mutate(Bytes(s.payload().begin(), s.payload().end()), rng);
          s.payload().assign(b.begin(), b.end());
          s.crc32(Crc32(s.payload().data(), s.payload().size()));
        }
        first = false;
        acting::PolicySlot slot;
        DropTally drops("fuzz");
        return slot.Offer(s, &drops);
      },
      6);
}

TEST(WireFuzz, DiscriminatorWeightsIntoTheLearnersImport) {
  config::DiscriminatorConfig cfg;
  rl::Discriminator source(cfg, 1);
  wire::Weights w;
  PackWeights(source.Export(), "discriminator", 5, &w);
  Header(&w.header(), "discriminator", 0);
  rl::Discriminator disc(cfg, 2);
  Fuzz<wire::WeightsPubSubType, wire::Weights>(
      "discriminator", w,
      [&](wire::Weights& s) {
        nn::NetParams p;
        std::string kind;
        if (!UnpackWeights(s, &p, &kind)) return false;
        try {  // as the learner does: a throw is counted as bad_params
          disc.Import(p);
        } catch (const std::runtime_error&) {
          return false;
        }
        return true;
      },
      7);
}

TEST(WireFuzz, ControlCommandsIntoTheirTargetAndPathChecks) {
  const std::filesystem::path run =
      std::filesystem::temp_directory_path() / ("mtq_fuzz_control_" + std::to_string(::getpid()));
  std::filesystem::create_directories(run / "data");
  wire::Control c;
  Header(&c.header(), "control", 0);
  c.command("export_prior");
  c.target("replay");
  c.args("data/prior.mtqd");
  Fuzz<wire::ControlPubSubType, wire::Control>(
      "control", c,
      [&](wire::Control& s) {
        if (!ControlTargets(s, "replay", 0) || s.command() != "export_prior") return false;
        std::string why;
        const std::string path = ExportPathInRunDir(run.string(), s.args(), &why);
        if (path.empty()) return false;
        EXPECT_EQ(path.rfind((run / "data").string(), 0), 0u) << path;
        return true;
      },
      8);
  std::filesystem::remove_all(run);
}

TEST(WireFuzz, StatusRowsIntoTheMonitorsCheckAndPrinting) {
  wire::Status s;
  Header(&s.header(), "replay", 0);
  s.state("ready");
  s.host("h");
  s.pid(42);
  s.counters_json(R"({"inserts": 10, "dropped": {"non_finite": 1}, "list": [1, 2, {"a": "b"}]})");
  Fuzz<wire::StatusPubSubType, wire::Status>(
      "status", s,
      [](wire::Status& row) {
        if (!tools::WellFormedStatus(row)) return false;
        tools::ProcessStatus ps{row.header().role(),
                                row.header().sender_id(),
                                row.state(),
                                row.host(),
                                row.pid(),
                                row.header().seq(),
                                row.header().stamp_ns(),
                                row.counters_json(),
                                0};
        const std::string json = tools::StatusesToJson({ps});
        EXPECT_TRUE(ParseJson(json).is_array()) << json;  // printed rows stay one JSON array
        return true;
      },
      9);
}

}  // namespace
}  // namespace mtq
