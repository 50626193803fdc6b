#include "core/dds_identity.h"

#include <openssl/evp.h>
#include <openssl/x509.h>

#include <memory>

#include "core/dds.h"

namespace mtq::dds {

std::string IdentityOfSender(const std::string& role, uint32_t id) {
  if (role == "control") return kOperatorIdentity;
  return role + "-" + std::to_string(id);
}

std::array<uint8_t, 6> GuidBitsOf(const std::string& identity) {
  // The subject as launch/mtqlib/security.py issues it (`-subj /O=mtqwale/CN=name`,
  // UTF8String entries), hashed as PKIDH.cpp's adjust_participant_key does.
  std::unique_ptr<X509_NAME, decltype(&X509_NAME_free)> name(X509_NAME_new(), X509_NAME_free);
  const auto add = [&](const char* field, const std::string& value) {
    if (X509_NAME_add_entry_by_txt(name.get(), field, MBSTRING_UTF8,
                                   reinterpret_cast<const unsigned char*>(value.data()),
                                   static_cast<int>(value.size()), -1, 0) != 1) {
      throw DdsError("cannot make the certificate subject of identity '" + identity + "'");
    }
  };
  add("O", "mtqwale");
  add("CN", identity);
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (X509_NAME_digest(name.get(), EVP_sha256(), md, &length) != 1 || length < 6) {
    throw DdsError("cannot hash the certificate subject of identity '" + identity + "'");
  }
  return {static_cast<uint8_t>(0x80 | (md[0] >> 1)),
          static_cast<uint8_t>((md[0] << 7) | (md[1] >> 1)),
          static_cast<uint8_t>((md[1] << 7) | (md[2] >> 1)),
          static_cast<uint8_t>((md[2] << 7) | (md[3] >> 1)),
          static_cast<uint8_t>((md[3] << 7) | (md[4] >> 1)),
          static_cast<uint8_t>((md[4] << 7) | (md[5] >> 1))};
}

WriterIdentity::WriterIdentity(const config::DdsConfig& dds) : enabled_(dds.security().enabled()) {}

bool WriterIdentity::WroteAs(const eprosima::fastdds::dds::SampleInfo& info,
                             const std::string& identity) const {
  return WroteAs(info.sample_identity.writer_guid(), identity);
}

bool WriterIdentity::WroteAs(const eprosima::fastrtps::rtps::GUID_t& writer,
                             const std::string& identity) const {
  if (!enabled_) return true;
  std::array<uint8_t, 6> bits;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = bits_.find(identity);
    if (it == bits_.end()) it = bits_.emplace(identity, GuidBitsOf(identity)).first;
    bits = it->second;
  }
  const auto& prefix = writer.guidPrefix.value;
  for (int i = 0; i < 6; ++i) {
    if (prefix[i] != bits[i]) return false;
  }
  return true;
}

bool FromItsIdentity(const WriterIdentity& identities, const wire::MsgHeader& header,
                     const eprosima::fastdds::dds::SampleInfo& info, DropTally* drops) {
  if (identities.WroteAsSender(info, header.role(), header.sender_id())) return true;
  drops->Drop("identity_mismatch", header.role() + ":" + std::to_string(header.sender_id()));
  return false;
}

}  // namespace mtq::dds
