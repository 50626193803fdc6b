#include "core/config.h"

#include <gtest/gtest.h>

namespace mtq {
namespace {

const std::string kData = MTQ_TESTDATA;

TEST(ConfigTest, GoodFileParsesWithDefaults) {
  LoadedConfig c = LoadRunConfig(kData + "/good.pbtxt");
  EXPECT_EQ(c.config().run_id(), "test-good");
  EXPECT_EQ(c.config().dds().domain_id(), 17u);
  EXPECT_FLOAT_EQ(c.config().sac().gamma(), 0.98f);
  EXPECT_EQ(c.config().sac().embedding(), config::SacConfig::ONE_HOT);
  EXPECT_FLOAT_EQ(c.config().sac().tau(), 0.005f);  // default
  EXPECT_EQ(c.config().cluster().process_size(), 4);
  EXPECT_EQ(c.config().cluster().process(2).tasks(0), "reach");
}

TEST(ConfigTest, OutOfRangeNamesFileLineColumnAndField) {
  try {
    LoadRunConfig(kData + "/bad_range.pbtxt");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad_range.pbtxt:4:3: sac.gamma"), std::string::npos) << msg;
    EXPECT_NE(msg.find("above the maximum 1"), std::string::npos) << msg;
  }
}

TEST(ConfigTest, UnknownFieldNamesLineAndField) {
  try {
    LoadRunConfig(kData + "/bad_field.pbtxt");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad_field.pbtxt:4:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("bogus_field"), std::string::npos) << msg;
  }
}

TEST(ConfigTest, TypeErrorIsReported) {
  try {
    ParseRunConfig("sac {\n  batch_size: \"big\"\n}\n", "t.pbtxt");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("t.pbtxt:2:"), std::string::npos) << e.what();
  }
}

TEST(ConfigTest, UnknownRoleAndDuplicateProcess) {
  try {
    ParseRunConfig("cluster {\n  process { role: \"actor\" }\n  process { role: \"pilot\" }\n}\n",
                   "c.pbtxt");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("c.pbtxt:3:13: cluster.process[1].role"),
              std::string::npos)
        << e.what();
  }
  try {
    ParseRunConfig("cluster {\n  process { role: \"actor\" }\n  process { role: \"actor\" }\n}\n",
                   "c.pbtxt");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate process actor:0"), std::string::npos)
        << e.what();
  }
}

TEST(ConfigTest, DescribeFallsBackToWrittenParent) {
  LoadedConfig c = ParseRunConfig("env {\n  novelty_radius: 0.1\n}\n", "e.pbtxt");
  EXPECT_EQ(c.Describe("env.tasks[0]", "unknown task"), "e.pbtxt:1:1: env.tasks[0]: unknown task");
  EXPECT_NE(c.Describe("sac.gamma", "x").find("not written"), std::string::npos);
}

TEST(ConfigTest, MissingFileIsAClearError) {
  EXPECT_THROW(LoadRunConfig("/nonexistent/run.pbtxt"), ConfigError);
}

// A participant id in the one file of a cluster would be every process's.
TEST(ConfigTest, AParticipantIdIsNotARunConfigField) {
  try {
    ParseRunConfig("dds {\n  participant_id: 30\n}\n", "p.pbtxt");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("p.pbtxt:2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("dds.participant_id"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(ParseRunConfig("dds { domain_id: 3 }", "p.pbtxt"));
}

// The error of `text` (a ConfigError's message), "" if it loads.
std::string ErrorOf(const std::string& text) {
  try {
    ParseRunConfig(text, "d.pbtxt");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, DiscoveryServersAndTheirProcessesAreChecked) {
  const std::string server =
      "dds {\n  insecure_network: true\n  discovery {\n    mode: SERVER\n    servers: "
      "\"10.0.0.1:11811\"\n  }\n}\n";
  EXPECT_EQ(ErrorOf(server + "cluster { process { role: \"discovery\" } }"), "");
  EXPECT_NE(ErrorOf("dds { discovery { mode: SERVER } }").find("dds.discovery.servers"),
            std::string::npos);
  const std::string bad = ErrorOf("dds {\n  discovery {\n    servers: \"10.0.0.1\"\n  }\n}\n");
  EXPECT_NE(bad.find("d.pbtxt:3:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("dds.discovery.servers[0]: '10.0.0.1' is not HOST:PORT"), std::string::npos)
      << bad;
  EXPECT_EQ(ErrorOf("dds { discovery { servers: \"mtq-discovery.mtq.svc:11811\" } }"), "");
  EXPECT_NE(ErrorOf("dds { discovery { servers: \"bad_name:11811\" } }").find("servers[0]"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dds { discovery { servers: \"10.0.0.1:70000\" } }").find("servers[0]"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dds { discovery { interfaces: \"eth0\" } }").find("interfaces[0]"),
            std::string::npos);
  // A server without an address, or without SERVER mode.
  EXPECT_NE(ErrorOf(server + "cluster { process { role: \"discovery\" id: 1 } }")
                .find("cluster.process[0].id: discovery server 1 has no address"),
            std::string::npos);
  EXPECT_NE(ErrorOf("cluster { process { role: \"discovery\" } }")
                .find("needs dds.discovery.mode SERVER"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dds { discovery { mode: PEERS } }").find("dds.discovery.peers"),
            std::string::npos);
  // A peer is an IPv4 address or a host name (a Kubernetes headless Service's).
  EXPECT_NE(ErrorOf("dds { discovery { mode: PEERS peers: \"10.0.0.300\" } }").find("peers[0]"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dds { discovery { mode: PEERS peers: \"box/2\" } }").find("peers[0]"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("dds { insecure_network: true discovery { mode: PEERS peers: \"box2\" } }"),
            "");
  EXPECT_EQ(ErrorOf("dds { insecure_network: true discovery { mode: PEERS peers: \"10.0.0.2\" } }"),
            "");
  EXPECT_NE(ErrorOf("dds { discovery { watcher: true } }").find("dds.discovery.watcher"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dds { security { enabled: true } discovery { mode: SERVER servers: "
                    "\"10.0.0.1:11811\" } }")
                .find("not supported"),
            std::string::npos);
}

// One host by default; a mode that reaches other hosts only secured or with
// the named opt-out, each refusal beside the config that passes.
TEST(ConfigTest, OnlyThisHostUnlessSecuredOrOptedOut) {
  const std::string elsewhere = "cluster { process { role: \"actor\" host: \"box2\" } }";
  EXPECT_EQ(ErrorOf("cluster { process { role: \"actor\" } }"), "");
  EXPECT_EQ(ErrorOf("cluster { process { role: \"actor\" host: \"127.0.0.1\" } }"), "");
  EXPECT_NE(ErrorOf(elsewhere).find("cluster.process[0].host: 'box2' is another host"),
            std::string::npos)
      << ErrorOf(elsewhere);
  for (const std::string mode : {"MULTICAST", "PEERS peers: \"10.0.0.2\""}) {
    const std::string open = "discovery { mode: " + mode + " } ";
    const std::string refused = ErrorOf("dds { " + open + "} " + elsewhere);
    EXPECT_NE(refused.find("dds.discovery.mode"), std::string::npos) << refused;
    EXPECT_NE(refused.find("dds.insecure_network: true"), std::string::npos) << refused;
    EXPECT_EQ(ErrorOf("dds { insecure_network: true " + open + "} " + elsewhere), "") << mode;
    EXPECT_EQ(ErrorOf("dds { security { enabled: true } " + open + "} " + elsewhere), "") << mode;
  }
  EXPECT_NE(ErrorOf("dds { discovery { interfaces: \"10.0.0.5\" } }").find("mode HOST"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dds { discovery { peers: \"10.0.0.5\" } }").find("mode HOST"),
            std::string::npos);
  EXPECT_EQ(ErrorOf("dds { insecure_network: true discovery { mode: MULTICAST interfaces: "
                    "\"10.0.0.5\" } }"),
            "");
}

TEST(ConfigTest, ARunConfigNamesNoIdentity) {
  EXPECT_EQ(ErrorOf("dds { security { enabled: true dir: \"sec\" } }"), "");
  EXPECT_NE(ErrorOf("dds { security { enabled: true identity: \"actor-1\" } }")
                .find("dds.security.identity: is per process"),
            std::string::npos);
}

TEST(ConfigTest, WindNeedsThreeValues) {
  EXPECT_THROW(ParseRunConfig("env { dynamics { wind: 1 wind: 2 } }", "w.pbtxt"), ConfigError);
  EXPECT_NO_THROW(ParseRunConfig("env { dynamics { wind: 1 wind: 2 wind: 0 } }", "w.pbtxt"));
}

// A limiter window that cannot hold one actor batch plus one learner batch
// deadlocks inserts against samples: refused at load, with the line.
TEST(ConfigTest, RateLimiterWindowMustHoldOneBatchEachWay) {
  const std::string tight =
      "actor { transitions_per_message: 50 }\nsac { batch_size: 32 }\n"
      "replay {\n  samples_per_insert: 256\n  error_buffer: 4000\n}\n";
  try {
    ParseRunConfig(tight, "r.pbtxt");
    FAIL() << "accepted a deadlocking limiter";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("r.pbtxt:5:3: replay.error_buffer: 4000 is too small"), std::string::npos)
        << what;
    EXPECT_NE(what.find("12832"), std::string::npos) << what;  // 50 x 256 + 32
  }
  // Start-up: the batch crossing min_size_to_sample may be 49 x 256 = 12544
  // samples over it, and nothing samples before: 8000 passes the running
  // window (16000 >= 12832) but not this one; 12544 fits exactly.
  const std::string head = "actor { transitions_per_message: 50 }\nsac { batch_size: 32 }\n";
  try {
    ParseRunConfig(head + "replay { samples_per_insert: 256 error_buffer: 8000 }\n", "r.pbtxt");
    FAIL() << "accepted a limiter that stalls before sampling starts";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("crosses min_size_to_sample"), std::string::npos)
        << e.what();
  }
  EXPECT_NO_THROW(
      ParseRunConfig(head + "replay { samples_per_insert: 256 error_buffer: 12544 }\n", "r.pbtxt"));
  // No limiter (0) needs no window.
  EXPECT_NO_THROW(ParseRunConfig("replay { samples_per_insert: 0 error_buffer: 0 }", "r.pbtxt"));
}

}  // namespace
}  // namespace mtq
