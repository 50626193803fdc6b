#include "core/dds_security.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <regex>
#include <vector>

#include "core/config.h"
#include "core/dds.h"

namespace mtq::dds {
namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Crl = std::unique_ptr<X509_CRL, Deleter<X509_CRL, X509_CRL_free>>;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  ERR_clear_error();
  throw DdsError("DDS security: " + path + ": " + what);
}

// OpenSSL's reason for the last failure, or `fallback`.
std::string OpenSslReason(const std::string& fallback) {
  const unsigned long e = ERR_peek_last_error();
  if (e == 0) return fallback;
  char buf[256];
  ERR_error_string_n(e, buf, sizeof(buf));
  return fallback + " (" + buf + ")";
}

Bio OpenFile(const std::string& path) {
  if (::access(path.c_str(), R_OK) != 0) {
    Fail(path, std::filesystem::exists(path) ? "not readable" : "missing");
  }
  Bio bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) Fail(path, "cannot be opened");
  return bio;
}

Cert ReadCertificate(const std::string& path) {
  Bio bio = OpenFile(path);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) Fail(path, OpenSslReason("not a PEM certificate"));
  return cert;
}

Store StoreOf(const std::string& ca_path) {
  Cert ca = ReadCertificate(ca_path);
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca.get()) != 1) {
    Fail(ca_path, OpenSslReason("cannot be used as a trust anchor"));
  }
  return store;
}

// The revocation list at `path`, checked against the identity CA `ca_path`
// (its signer), added to `store` with CRL checking on.
void AddRevocationList(const std::string& path, const std::string& ca_path, X509_STORE* store) {
  Bio bio = OpenFile(path);
  Crl crl(PEM_read_bio_X509_CRL(bio.get(), nullptr, nullptr, nullptr));
  if (!crl) Fail(path, OpenSslReason("not a PEM revocation list"));
  Cert ca = ReadCertificate(ca_path);
  Key ca_key(X509_get_pubkey(ca.get()));
  if (!ca_key || X509_CRL_verify(crl.get(), ca_key.get()) != 1) {
    Fail(path, OpenSslReason("is not signed by " + ca_path));
  }
  if (X509_STORE_add_crl(store, crl.get()) != 1 ||
      X509_STORE_set_flags(store, X509_V_FLAG_CRL_CHECK) != 1) {
    Fail(path, OpenSslReason("cannot be used"));
  }
}

std::string SubjectOf(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<size_t>(n));
}

// Verifies the S/MIME document at `path` against the CA in `store` and
// returns the signed content.
std::string VerifiedDocument(const std::string& path, X509_STORE* store,
                             const std::string& ca_path) {
  Bio bio = OpenFile(path);
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(bio.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) Fail(path, OpenSslReason("not an S/MIME signed document"));
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store, content.get(), out.get(), PKCS7_TEXT) != 1) {
    Fail(path, OpenSslReason("its signature does not verify against " + ca_path +
                             " (edited after signing, or signed by another CA)"));
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<size_t>(n));
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\n");
  const size_t b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

}  // namespace

SecurityFiles SecurityFilesOf(const config::DdsSecurity& security) {
  const std::string& who = security.identity();
  if (who.empty()) throw DdsError("DDS security is on but this process has no identity");
  if (!std::regex_match(who, std::regex("[A-Za-z0-9_.-]+")) || who == "." || who == "..") {
    throw DdsError("DDS security identity '" + who + "' is not a plain name");
  }
  const std::filesystem::path dir = ResolveRepoPath(security.dir());
  const std::filesystem::path mine = dir / "identities" / who;
  SecurityFiles f;
  f.identity_ca = (dir / "identity_ca.pem").string();
  f.permissions_ca = (dir / "permissions_ca.pem").string();
  f.governance = (dir / "governance.p7s").string();
  f.certificate = (mine / "cert.pem").string();
  f.private_key = (mine / "key.pem").string();
  f.permissions = (mine / "permissions.p7s").string();
  if (std::filesystem::exists(dir / "identity_crl.pem")) {
    f.identity_crl = (dir / "identity_crl.pem").string();
  }
  return f;
}

void CheckSecurityFiles(const SecurityFiles& f) {
  Store identity_store = StoreOf(f.identity_ca);
  if (!f.identity_crl.empty())
    AddRevocationList(f.identity_crl, f.identity_ca, identity_store.get());
  Cert cert = ReadCertificate(f.certificate);
  StoreCtx ctx(X509_STORE_CTX_new());
  if (!ctx || X509_STORE_CTX_init(ctx.get(), identity_store.get(), cert.get(), nullptr) != 1) {
    Fail(f.certificate, OpenSslReason("cannot be checked"));
  }
  if (X509_verify_cert(ctx.get()) != 1) {
    Fail(f.certificate,
         std::string(X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()))) +
             " (checked against " + f.identity_ca +
             (f.identity_crl.empty() ? "" : " and " + f.identity_crl) + ")");
  }
  {
    Bio bio = OpenFile(f.private_key);
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) Fail(f.private_key, OpenSslReason("not a PEM private key"));
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      Fail(f.private_key, "is not the key of " + f.certificate);
    }
  }
  Store permissions_store = StoreOf(f.permissions_ca);
  VerifiedDocument(f.governance, permissions_store.get(), f.permissions_ca);
  const std::string permissions =
      VerifiedDocument(f.permissions, permissions_store.get(), f.permissions_ca);
  // Fast DDS grants a participant the rules whose subject is its certificate's.
  const std::string subject = SubjectOf(cert.get());
  std::smatch m;
  const std::regex subject_re("<subject_name>([^<]*)</subject_name>");
  bool granted = false;
  for (auto it = std::sregex_iterator(permissions.begin(), permissions.end(), subject_re);
       it != std::sregex_iterator(); ++it) {
    granted = granted || Trim((*it)[1]) == subject;
  }
  if (!granted) Fail(f.permissions, "grants nothing to " + subject + " (" + f.certificate + ")");
}

void CheckSecurity(const config::DdsConfig& dds) {
  if (dds.security().enabled()) CheckSecurityFiles(SecurityFilesOf(dds.security()));
}

void AddSecurityProperties(const SecurityFiles& f,
                           eprosima::fastdds::dds::DomainParticipantQos* qos) {
  auto& props = qos->properties().properties();
  const auto add = [&](const std::string& name, const std::string& value) {
    props.emplace_back(name, value);
  };
  const auto file = [](const std::string& path) {
    return "file://" + std::filesystem::absolute(path).string();
  };
  add("dds.sec.auth.plugin", "builtin.PKI-DH");
  add("dds.sec.auth.builtin.PKI-DH.identity_ca", file(f.identity_ca));
  add("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(f.certificate));
  add("dds.sec.auth.builtin.PKI-DH.private_key", file(f.private_key));
  if (!f.identity_crl.empty()) {
    add("dds.sec.auth.builtin.PKI-DH.identity_crl", file(f.identity_crl));
  }
  add("dds.sec.access.plugin", "builtin.Access-Permissions");
  add("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(f.permissions_ca));
  add("dds.sec.access.builtin.Access-Permissions.governance", file(f.governance));
  add("dds.sec.access.builtin.Access-Permissions.permissions", file(f.permissions));
  add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace mtq::dds
