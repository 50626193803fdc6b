#include "core/dds_discovery.h"

#include <arpa/inet.h>
#include <netdb.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <spdlog/spdlog.h>

#include "core/config.h"
#include "core/dds.h"

namespace mtq::dds {
namespace {

// Participant ids 0-119: the launcher's 20-119 and the tools' lowest free
// (config.proto DdsConfig.participant_id).
constexpr uint32_t kParticipantIds = 120;

// An IPv4 address as is; a host name (a Kubernetes Service's) resolved to
// every address it has (a headless Service's: one per pod), or none with the
// resolver's reason in `why`.
std::vector<std::string> ResolveIPv4(const std::string& host, std::string* why) {
  in_addr addr;
  if (inet_pton(AF_INET, host.c_str(), &addr) == 1) return {host};
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;  // one entry per address, not one per socket type
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    *why = gai_strerror(rc);
    return {};
  }
  std::vector<std::string> ips;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    char text[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ai_addr)->sin_addr, text,
              sizeof(text));
    if (std::find(ips.begin(), ips.end(), text) == ips.end()) ips.push_back(text);
  }
  freeaddrinfo(found);
  return ips;
}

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
                       discovery.servers(i) + "' is not HOST:PORT");
      }
      std::string why;
      const std::vector<std::string> ips = ResolveIPv4(at.ip, &why);
      if (ips.empty()) throw DdsError("discovery server '" + at.ip + "' does not resolve: " + why);
      at.ip = ips.front();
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
  const bool host = discovery.mode() == config::DdsDiscovery::HOST;
  const bool peers = discovery.mode() == config::DdsDiscovery::PEERS;
  // Port 0: Fast DDS fills in this participant's discovery port, and for an
  // initial peer tries the discovery port of every participant id below the
  // UDP transport's maxInitialPeersRange.
  const auto any_port = [](const std::string& ip) {
    rtps::Locator_t locator;
    rtps::IPLocator::setIPv4(locator, ip);
    locator.port = 0;
    return locator;
  };
  if (peers || host) {
    auto& list = qos->wire_protocol().builtin.initialPeersList;
    list.clear();
    if (host) list.push_back(any_port("127.0.0.1"));
    for (const std::string& peer : discovery.peers()) {
      // A name is every address it has now. One that has none yet (a
      // headless Service of pods not yet up) is left out: those pods reach
      // this process if their own peers name it.
      std::string why;
      const std::vector<std::string> ips = ResolveIPv4(peer, &why);
      if (ips.empty()) {
        spdlog::warn("dds.discovery.peers: '{}' does not resolve ({}); it is left out", peer, why);
      }
      for (const std::string& ip : ips) list.push_back(any_port(ip));
    }
  }
  if (host) {
    // A unicast discovery locator and no multicast one: Fast DDS then opens
    // no multicast socket (RTPSParticipantImpl fills the defaults only when
    // both lists are empty), so nothing listens on 0.0.0.0.
    auto& builtin = qos->wire_protocol().builtin;
    builtin.metatrafficMulticastLocatorList.clear();
    builtin.metatrafficUnicastLocatorList.clear();
    builtin.metatrafficUnicastLocatorList.push_back(any_port("127.0.0.1"));
  }
  if (discovery.interfaces_size() > 0 || peers || host) {
    for (auto& transport : qos->transport().user_transports) {
      const auto udp =
          std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport);
      if (!udp) continue;
      // A copy: the profile's descriptor is shared by every participant made from it.
      auto mine = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*udp);
      if (host) {
        mine->interfaceWhiteList.assign(1, "127.0.0.1");
      } else if (discovery.interfaces_size() > 0) {
        mine->interfaceWhiteList.assign(discovery.interfaces().begin(),
                                        discovery.interfaces().end());
      }
      if (peers || host) mine->maxInitialPeersRange = kParticipantIds;
      transport = mine;
    }
  }
}

}  // namespace mtq::dds
