// Which certificate wrote a sample. With DDS Security on, Fast DDS's PKI-DH
// plugin derives the first 47 bits of every participant's GUID prefix from
// the SHA-256 of its certificate's subject and checks them against the
// certificate at the handshake, so a sample's writer GUID names the identity
// that wrote it. A receiver compares that with the role and id the sample's
// header claims: actor 0's certificate cannot write as actor 1, the
// discriminator cannot ask as the learner, a monitor cannot write at all.
#ifndef MTQ_CORE_DDS_IDENTITY_H_
#define MTQ_CORE_DDS_IDENTITY_H_

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/Guid.h>

#include "core/drop_tally.h"
#include "idl/config.pb.h"
#include "idl/mtq_wire.h"

namespace mtq::dds {

// The identity (certificate `CN=<name>,O=mtqwale`) a sample header's role
// and id must come from: "actor-3"; mtq-control's commands (role "control")
// come from "operator".
std::string IdentityOfSender(const std::string& role, uint32_t id);

// The first 6 bytes of the GUID prefix of a participant holding the
// certificate of `identity`: a marker bit and 47 bits of the subject's hash.
std::array<uint8_t, 6> GuidBitsOf(const std::string& identity);

class WriterIdentity {
 public:
  // Off (every sample passes) without dds.security: no certificate names
  // the writer then.
  explicit WriterIdentity(const config::DdsConfig& dds);
  bool enabled() const { return enabled_; }
  // True if the writer of the sample holds the certificate of `identity`.
  bool WroteAs(const eprosima::fastdds::dds::SampleInfo& info, const std::string& identity) const;
  bool WroteAs(const eprosima::fastrtps::rtps::GUID_t& writer, const std::string& identity) const;
  // True if the writer holds the certificate a header's role and id name
  // (IdentityOfSender); without security at once, with no name made.
  bool WroteAsSender(const eprosima::fastdds::dds::SampleInfo& info, const std::string& role,
                     uint32_t id) const {
    return !enabled_ || WroteAs(info, IdentityOfSender(role, id));
  }

 private:
  bool enabled_;
  mutable std::mutex mu_;
  mutable std::map<std::string, std::array<uint8_t, 6>> bits_;  // guarded by mu_
};

// True if the sample's header names the identity that wrote it (always
// without security); else the sample is counted in `drops` as
// "identity_mismatch" with the claimed role:id, and the caller drops it.
bool FromItsIdentity(const WriterIdentity& identities, const wire::MsgHeader& header,
                     const eprosima::fastdds::dds::SampleInfo& info, DropTally* drops);

}  // namespace mtq::dds

#endif  // MTQ_CORE_DDS_IDENTITY_H_
