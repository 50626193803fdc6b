// dds.discovery applied to a participant's QoS: peers by address or by name
// (a Kubernetes headless Service's), resolved when the process starts.
#include <cstdlib>
#include <string>
#include <vector>

#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>

#include "core/dds.h"
#include "core/dds_discovery.h"

namespace mtq::dds {
namespace {

std::vector<std::string> InitialPeers(const config::DdsDiscovery& d) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  ApplyDiscovery(d, &qos);
  std::vector<std::string> out;
  for (const auto& locator : qos.wire_protocol().builtin.initialPeersList) {
    out.push_back(eprosima::fastrtps::rtps::IPLocator::toIPv4string(locator));
  }
  return out;
}

// A name of no answer fails at once where no nameserver answers (this
// machine's kind): one try of a second, not the resolver's default 5 s x 2.
class DiscoveryTest : public ::testing::Test {
 protected:
  void SetUp() override { ::setenv("RES_OPTIONS", "timeout:1 attempts:1", 1); }
};

TEST_F(DiscoveryTest, PeersByNameAreResolvedAndOneThatDoesNotResolveIsLeftOut) {
  config::DdsDiscovery d;
  d.set_mode(config::DdsDiscovery::PEERS);
  d.add_peers("10.0.0.2");
  d.add_peers("localhost");
  EXPECT_EQ(InitialPeers(d), (std::vector<std::string>{"10.0.0.2", "127.0.0.1"}));
  d.add_peers("no-such-host.invalid");  // RFC 2606: never resolves
  EXPECT_EQ(InitialPeers(d), (std::vector<std::string>{"10.0.0.2", "127.0.0.1"}));
}

TEST_F(DiscoveryTest, ADiscoveryServerThatDoesNotResolveIsAnError) {
  config::DdsDiscovery d;
  d.set_mode(config::DdsDiscovery::SERVER);
  d.add_servers("localhost:11811");
  EXPECT_NO_THROW(InitialPeers(d));  // the control
  d.add_servers("no-such-host.invalid:11811");
  try {
    InitialPeers(d);
    ADD_FAILURE() << "no error for a server that does not resolve";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("'no-such-host.invalid' does not resolve"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mtq::dds
