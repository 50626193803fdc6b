#include "core/dds_discovery.h"

#include <memory>
#include <string>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "core/config.h"
#include "core/dds.h"

namespace mtq::dds {
namespace {

// Participant ids 0-119: the launcher's 20-119 and the tools' lowest free
// (config.proto DdsConfig.participant_id).
constexpr uint32_t kParticipantIds = 120;

}  // namespace

void ApplyDiscovery(const config::DdsDiscovery& discovery,
                    eprosima::fastdds::dds::DomainParticipantQos* qos) {
  namespace rtps = eprosima::fastrtps::rtps;
  if (discovery.mode() == config::DdsDiscovery::SERVER) {
    auto& d = qos->wire_protocol().builtin.discovery_config;
    d.discoveryProtocol = discovery.watcher() ? rtps::DiscoveryProtocol_t::SUPER_CLIENT
                                              : rtps::DiscoveryProtocol_t::CLIENT;
    d.m_DiscoveryServers.clear();
    for (int i = 0; i < discovery.servers_size(); ++i) {
      HostPort at;
      if (!ParseHostPort(discovery.servers(i), &at)) {
        throw DdsError("dds.discovery.servers[" + std::to_string(i) + "]: '" +
                       discovery.servers(i) + "' is not IPv4:port");
      }
      rtps::RemoteServerAttributes server;
      // `fastdds discovery -i N` takes the default prefix of id N.
      rtps::get_server_client_default_guidPrefix(i, server.guidPrefix);
      rtps::Locator_t locator;
      rtps::IPLocator::setIPv4(locator, at.ip);
      locator.port = at.port;
      server.metatrafficUnicastLocatorList.push_back(locator);
      d.m_DiscoveryServers.push_back(server);
    }
  }
  const bool peers = discovery.mode() == config::DdsDiscovery::PEERS;
  if (peers) {
    // Port 0: Fast DDS tries the peer's discovery port of every participant
    // id below the UDP transport's maxInitialPeersRange.
    auto& list = qos->wire_protocol().builtin.initialPeersList;
    list.clear();
    for (const std::string& ip : discovery.peers()) {
      rtps::Locator_t locator;
      rtps::IPLocator::setIPv4(locator, ip);
      locator.port = 0;
      list.push_back(locator);
    }
  }
  if (discovery.interfaces_size() > 0 || peers) {
    for (auto& transport : qos->transport().user_transports) {
      const auto udp =
          std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport);
      if (!udp) continue;
      // A copy: the profile's descriptor is shared by every participant made from it.
      auto mine = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*udp);
      if (discovery.interfaces_size() > 0) {
        mine->interfaceWhiteList.assign(discovery.interfaces().begin(),
                                        discovery.interfaces().end());
      }
      if (peers) mine->maxInitialPeersRange = kParticipantIds;
      transport = mine;
    }
  }
}

}  // namespace mtq::dds
