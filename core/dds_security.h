// DDS Security for a participant: which files of the security folder a
// process uses, a check of them before anything starts, and the participant
// properties that load Fast DDS's builtin plugins (PKI-DH authentication,
// Access-Permissions, AES-GCM-GMAC). The folder is made by
// `launch/mtq security init` (launch/mtqlib/security.py; docs/security.md):
//
//   DIR/identity_ca.pem  DIR/permissions_ca.pem  DIR/governance.p7s
//   DIR/identity_crl.pem (the identity CA's revocation list; optional)
//   DIR/identities/<identity>/{cert.pem,key.pem,permissions.p7s}
#ifndef MTQ_CORE_DDS_SECURITY_H_
#define MTQ_CORE_DDS_SECURITY_H_

#include <string>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "idl/config.pb.h"

namespace mtq::dds {

struct SecurityFiles {
  std::string identity_ca;     // trust anchor of every participant's certificate
  std::string permissions_ca;  // signer of the governance and the permissions
  std::string governance;      // S/MIME: what the domain protects
  std::string certificate;     // this process's identity
  std::string private_key;
  std::string permissions;  // S/MIME: what this identity may publish and read
  // The identity CA's revocation list, "" when the folder has none: Fast DDS
  // refuses a peer whose certificate it lists, CheckSecurityFiles our own.
  std::string identity_crl;
};

// The files of `security.identity` in `security.dir` (resolved against
// MTQ_ROOT). Throws DdsError when the identity is empty or not a plain name.
SecurityFiles SecurityFilesOf(const config::DdsSecurity& security);

// What Fast DDS would refuse, said before it is asked, with the file named:
// a missing or unreadable file, a certificate not issued by the identity CA,
// outside its validity or revoked, a key that is not the certificate's, a document
// whose signature does not verify against the permissions CA. Throws
// DdsError ("path: what is wrong").
void CheckSecurityFiles(const SecurityFiles& files);

// CheckSecurityFiles of this process's identity when dds.security is on: what
// a service calls first, so that nothing (a WAL, a log, a checkpoint) is
// touched by a process that could never join.
void CheckSecurity(const config::DdsConfig& dds);

// Adds the dds.sec.* properties of the builtin plugins over `files`.
void AddSecurityProperties(const SecurityFiles& files,
                           eprosima::fastdds::dds::DomainParticipantQos* qos);

}  // namespace mtq::dds

#endif  // MTQ_CORE_DDS_SECURITY_H_
