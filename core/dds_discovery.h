// How a participant finds the others (dds.discovery): on this host only
// (loopback and shared memory, the default), Fast DDS's multicast simple
// discovery, or a client of the run's discovery servers (the
// launcher's `discovery` processes, `fastdds discovery`), or unicast to a
// fixed list of peers, and which network
// interfaces its UDP transport may use. docs/hosts.md.
#ifndef MTQ_CORE_DDS_DISCOVERY_H_
#define MTQ_CORE_DDS_DISCOVERY_H_

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "idl/config.pb.h"

namespace mtq::dds {

// HOST mode: the UDPv4 transports get the loopback whitelist, discovery goes
// unicast to 127.0.0.1 on every participant id's port, and no multicast
// locator is opened. SERVER mode: the participant becomes a client of every server (a super
// client when `discovery.watcher`, so that it learns every endpoint, not
// only those it matches). PEERS: the peers become the initial peers, tried on
// every participant id's port; a name is resolved now to every address it
// has, and one that does not resolve is left out with a warning. `interfaces`: the UDPv4 transports of the profile
// get that whitelist. Throws DdsError for an address that does not parse
// (the config check reports it first, with the field).
void ApplyDiscovery(const config::DdsDiscovery& discovery,
                    eprosima::fastdds::dds::DomainParticipantQos* qos);

}  // namespace mtq::dds

#endif  // MTQ_CORE_DDS_DISCOVERY_H_
