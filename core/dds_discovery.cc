#include "core/dds_discovery.h"

#include <memory>
#include <string>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "core/config.h"
#include "core/dds.h"

namespace mtq::dds {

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
  if (discovery.interfaces_size() > 0) {
    for (auto& transport : qos->transport().user_transports) {
      const auto udp =
          std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport);
      if (!udp) continue;
      // A copy: the profile's descriptor is shared by every participant made from it.
      auto mine = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*udp);
      mine->interfaceWhiteList.assign(discovery.interfaces().begin(), discovery.interfaces().end());
      transport = mine;
    }
  }
}

}  // namespace mtq::dds
