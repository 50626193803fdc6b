#include "core/config.h"

#include <arpa/inet.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/text_format.h>

#include "core/text_proto.h"

namespace mtq {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;
using google::protobuf::TextFormat;

std::string IndexedName(const FieldDescriptor* f, int index) {
  return f->is_repeated() ? f->name() + "[" + std::to_string(index) + "]" : f->name();
}

double NumericValue(const Message& m, const FieldDescriptor* f, int index) {
  const Reflection* r = m.GetReflection();
  const bool rep = f->is_repeated();
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(m, f, index) : r->GetInt32(m, f);
    case FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(m, f, index) : r->GetInt64(m, f));
    case FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(m, f, index) : r->GetUInt32(m, f);
    case FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(m, f, index) : r->GetUInt64(m, f));
    case FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r->GetRepeatedFloat(m, f, index) : r->GetFloat(m, f);
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f);
    default:
      return 0;
  }
}

bool IsNumeric(const FieldDescriptor* f) {
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
    case FieldDescriptor::CPPTYPE_FLOAT:
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return true;
    default:
      return false;
  }
}

std::string FormatNumber(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// Records where every written field is and checks the (min)/(max)/(nonempty)
// options of every field, written or defaulted.
void Walk(const Message& m, const TextFormat::ParseInfoTree* tree, const std::string& prefix,
          const LoadedConfig& loaded, std::map<std::string, std::pair<int, int>>* locations,
          bool record_only) {
  const google::protobuf::Descriptor* d = m.GetDescriptor();
  const Reflection* r = m.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    const int count = f->is_repeated() ? r->FieldSize(m, f) : 1;
    for (int k = 0; k < count; ++k) {
      const std::string path = prefix + IndexedName(f, k);
      if (tree != nullptr) {
        const auto loc = tree->GetLocation(f, f->is_repeated() ? k : -1);
        if (loc.line >= 0) (*locations)[path] = {loc.line + 1, loc.column + 1};
      }
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        const bool present = f->is_repeated() || r->HasField(m, f);
        const Message& sub =
            f->is_repeated() ? r->GetRepeatedMessage(m, f, k) : r->GetMessage(m, f);
        const TextFormat::ParseInfoTree* subtree =
            (tree != nullptr && present) ? tree->GetTreeForNested(f, f->is_repeated() ? k : -1)
                                         : nullptr;
        Walk(sub, subtree, path + ".", loaded, locations, record_only);
        continue;
      }
      if (record_only) continue;
      const auto& opts = f->options();
      if (IsNumeric(f)) {
        const double v = NumericValue(m, f, k);
        if (!std::isfinite(v)) loaded.Fail(path, "value must be finite");
        if (opts.HasExtension(config::min) && v < opts.GetExtension(config::min)) {
          loaded.Fail(path, FormatNumber(v) + " is below the minimum " +
                                FormatNumber(opts.GetExtension(config::min)));
        }
        if (opts.HasExtension(config::max) && v > opts.GetExtension(config::max)) {
          loaded.Fail(path, FormatNumber(v) + " is above the maximum " +
                                FormatNumber(opts.GetExtension(config::max)));
        }
      }
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_STRING && opts.GetExtension(config::nonempty)) {
        const std::string v = f->is_repeated() ? r->GetRepeatedString(m, f, k) : r->GetString(m, f);
        if (v.empty()) loaded.Fail(path, "must not be empty");
      }
    }
  }
}

// dds.discovery against the layout's discovery processes (the servers).
void CheckDiscovery(const LoadedConfig& loaded) {
  const auto& d = loaded.config().dds().discovery();
  if (d.has_watcher()) {
    loaded.Fail("dds.discovery.watcher", "is set by the watching tools, not a run-config field");
  }
  for (int i = 0; i < d.servers_size(); ++i) {
    HostPort at;
    if (!ParseHostPort(d.servers(i), &at)) {
      loaded.Fail("dds.discovery.servers[" + std::to_string(i) + "]",
                  "'" + d.servers(i) + "' is not HOST:PORT (10.0.0.1:11811, or a name)");
    }
  }
  for (int i = 0; i < d.peers_size(); ++i) {
    if (!IsHostAddress(d.peers(i))) {
      loaded.Fail("dds.discovery.peers[" + std::to_string(i) + "]",
                  "'" + d.peers(i) + "' is not an IPv4 address or a host name");
    }
  }
  if (d.mode() == config::DdsDiscovery::PEERS && d.peers_size() == 0) {
    loaded.Fail("dds.discovery.peers", "mode PEERS needs the hosts' addresses");
  }
  for (int i = 0; i < d.interfaces_size(); ++i) {
    in_addr addr;
    if (inet_pton(AF_INET, d.interfaces(i).c_str(), &addr) != 1) {
      loaded.Fail("dds.discovery.interfaces[" + std::to_string(i) + "]",
                  "'" + d.interfaces(i) + "' is not an IPv4 address");
    }
  }
  const bool server = d.mode() == config::DdsDiscovery::SERVER;
  if (server && d.servers_size() == 0) {
    loaded.Fail("dds.discovery.servers", "mode SERVER needs at least one server address");
  }
  if (server && loaded.config().dds().security().enabled()) {
    loaded.Fail("dds.discovery.mode",
                "SERVER with dds.security is not supported: `fastdds discovery` takes no "
                "security files, so secured clients cannot authenticate it");
  }
  const auto& dds = loaded.config().dds();
  const auto& cluster = loaded.config().cluster();
  if (d.mode() == config::DdsDiscovery::HOST) {
    if (d.interfaces_size() > 0) {
      loaded.Fail("dds.discovery.interfaces",
                  "mode HOST uses the loopback interface only; name interfaces with MULTICAST, "
                  "PEERS or SERVER");
    }
    if (d.peers_size() > 0) {
      loaded.Fail("dds.discovery.peers", "mode HOST has no peers; peers need mode PEERS");
    }
    for (int i = 0; i < cluster.process_size(); ++i) {
      const std::string& host = cluster.process(i).host();
      if (host == "localhost" || host == "127.0.0.1") continue;
      loaded.Fail(
          "cluster.process[" + std::to_string(i) + "].host",
          "'" + host +
              "' is another host, and dds.discovery.mode HOST (the default) "
              "reaches this host only: set mode MULTICAST, PEERS or SERVER, with dds.security "
              "(docs/security.md) or dds.insecure_network: true");
    }
  } else if (!dds.security().enabled() && !dds.insecure_network()) {
    loaded.Fail("dds.discovery.mode",
                std::string(config::DdsDiscovery::Mode_Name(d.mode())) +
                    " reaches other hosts, and without dds.security anyone on their networks "
                    "can read the run's topics and write samples and commands to it: turn on "
                    "dds.security (docs/security.md), or set dds.insecure_network: true to run "
                    "open on a network you trust");
  }
  for (int i = 0; i < cluster.process_size(); ++i) {
    const auto& p = cluster.process(i);
    if (p.role() != "discovery") continue;
    const std::string path = "cluster.process[" + std::to_string(i) + "]";
    if (!server) loaded.Fail(path + ".role", "a discovery server needs dds.discovery.mode SERVER");
    if (static_cast<int>(p.id()) >= d.servers_size()) {
      loaded.Fail(path + ".id", "discovery server " + std::to_string(p.id()) +
                                    " has no address in dds.discovery.servers (" +
                                    std::to_string(d.servers_size()) + " given)");
    }
  }
}

void CheckCluster(const LoadedConfig& loaded) {
  const auto& cluster = loaded.config().cluster();
  std::set<std::pair<std::string, uint32_t>> seen;
  for (int i = 0; i < cluster.process_size(); ++i) {
    const auto& p = cluster.process(i);
    const std::string path = "cluster.process[" + std::to_string(i) + "]";
    if (!IsKnownRole(p.role())) {
      loaded.Fail(path + ".role",
                  "unknown role '" + p.role() +
                      "' (known: actor, replay, learner, discriminator, heartbeat, discovery)");
    }
    if (!seen.insert({p.role(), p.id()}).second) {
      loaded.Fail(path + ".id", "duplicate process " + p.role() + ":" + std::to_string(p.id()));
    }
  }
  // One file serves every process of the cluster: one id in it would be
  // every process's, and all but the first would clash.
  if (loaded.config().dds().has_participant_id()) {
    loaded.Fail("dds.participant_id",
                "is per process (--participant-id, which the launcher sets), not a run-config "
                "field");
  }
  // The same for the certificate: a name here would be every process's.
  if (loaded.config().dds().security().has_identity()) {
    loaded.Fail("dds.security.identity",
                "is per process (role-id of its layout entry; monitor or operator for the tools), "
                "not a run-config field");
  }
  CheckDiscovery(loaded);
  const auto& wind = loaded.config().env().dynamics().wind();
  if (wind.size() != 0 && wind.size() != 3) {
    loaded.Fail("env.dynamics.wind",
                "needs exactly 3 values (x, y, z), got " + std::to_string(wind.size()));
  }
}

// The replay's samples-per-insert limiter admits whole batches. Inserts stop
// when the samples lag by more than error_buffer, samples when they lead by
// more, and nothing is sampled below min_size_to_sample. Two windows must
// hold, or inserts and samples wait for each other forever:
//  - running: one actor batch plus one learner batch within 2 x error_buffer;
//  - start-up: the batch that crosses min_size_to_sample (up to
//    transitions_per_message - 1 items over it) within error_buffer.
void CheckRateLimiter(const LoadedConfig& loaded) {
  const auto& c = loaded.config();
  const double spi = c.replay().samples_per_insert();
  if (spi <= 0) return;
  const double eb = c.replay().error_buffer();
  const double tpm = c.actor().transitions_per_message();
  const double running = spi * tpm + c.sac().batch_size();
  const double start = spi * (tpm - 1);
  if (2.0 * eb < running) {
    loaded.Fail("replay.error_buffer",
                FormatNumber(eb) +
                    " is too small: 2 x error_buffer must hold one actor batch of samples "
                    "(actor.transitions_per_message x replay.samples_per_insert) plus one "
                    "sac.batch_size, " +
                    FormatNumber(running) + ", or inserts and samples block each other");
  }
  if (eb < start) {
    loaded.Fail("replay.error_buffer",
                FormatNumber(eb) +
                    " is too small: the insert that crosses min_size_to_sample may carry "
                    "(actor.transitions_per_message - 1) x replay.samples_per_insert = " +
                    FormatNumber(start) + " samples over it, and nothing samples before");
  }
}

}  // namespace

std::string LoadedConfig::Describe(const std::string& field_path,
                                   const std::string& message) const {
  std::string path = field_path;
  while (true) {
    auto it = locations_.find(path);
    if (it != locations_.end()) {
      return file_ + ":" + std::to_string(it->second.first) + ":" +
             std::to_string(it->second.second) + ": " + field_path + ": " + message;
    }
    const size_t cut = path.find_last_of(".[");
    if (cut == std::string::npos || cut == 0) break;
    path = path.substr(0, cut);
  }
  return file_ + ": " + field_path + ": " + message + " (field not written in the file)";
}

void LoadedConfig::Fail(const std::string& field_path, const std::string& message) const {
  throw ConfigError(Describe(field_path, message));
}

LoadedConfig ParseRunConfig(const std::string& text, const std::string& file) {
  LoadedConfig loaded;
  loaded.file_ = file;
  TextFormat::Parser parser;
  TextParseCollector errors(file);
  TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &loaded.config_)) {
    throw ConfigError(errors.First(file + ": cannot parse"));
  }
  Walk(loaded.config_, &tree, "", loaded, &loaded.locations_, /*record_only=*/true);
  Walk(loaded.config_, nullptr, "", loaded, &loaded.locations_, /*record_only=*/false);
  CheckCluster(loaded);
  CheckRateLimiter(loaded);
  return loaded;
}

LoadedConfig LoadRunConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseRunConfig(ss.str(), path);
}

std::string RepoRoot() {
  const char* env = std::getenv("MTQ_ROOT");
  if (env != nullptr && *env != '\0') return env;
#ifdef MTQ_SOURCE_ROOT
  return MTQ_SOURCE_ROOT;
#else
  return ".";
#endif
}

std::string ResolveRepoPath(const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  return RepoRoot() + "/" + path;
}

int RoleCount(const config::ClusterConfig& cluster, const std::string& role) {
  int n = 0;
  for (const auto& p : cluster.process()) n += p.role() == role;
  return n;
}

bool IsHostAddress(const std::string& host) {
  in_addr addr;
  const bool name = !host.empty() && host.size() <= 253 &&
                    host.find_first_not_of(
                        "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                        "0123456789.-") == std::string::npos &&
                    host.find_first_not_of("0123456789.") != std::string::npos &&
                    host.front() != '-' && host.front() != '.';
  return name || inet_pton(AF_INET, host.c_str(), &addr) == 1;
}

bool ParseHostPort(const std::string& text, HostPort* out) {
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos) return false;
  const std::string ip = text.substr(0, colon), port = text.substr(colon + 1);
  if (!IsHostAddress(ip)) return false;
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos)
    return false;
  const int n = std::stoi(port);
  if (n < 1 || n > 65535) return false;
  out->ip = ip;
  out->port = static_cast<uint16_t>(n);
  return true;
}

std::string RoleBinary(const config::RunConfig& cfg, const std::string& role) {
  if (role == "actor" && cfg.actor().single_life()) return "mtq-life-actor";
  if (role == "discovery") return "fastdds";  // `fastdds discovery` of fastdds-tools
  return "mtq-" + role;
}

bool IsKnownRole(const std::string& role) {
  static const std::set<std::string> kRoles = {"actor",         "replay",    "learner",
                                               "discriminator", "heartbeat", "discovery"};
  return kRoles.count(role) > 0;
}

}  // namespace mtq
