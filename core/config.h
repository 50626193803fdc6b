// Loading and validating the run configuration (Protobuf text format).
//
// Every error names the file, the line and column (1-based) and the field
// path, e.g. "run.pbtxt:12:3: sac.gamma: 1.5 is above the maximum 1".
#ifndef MTQ_CORE_CONFIG_H_
#define MTQ_CORE_CONFIG_H_

#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "idl/config.pb.h"

namespace mtq {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A parsed config plus where each field was written, so that checks made
// later (e.g. an unknown task name) can point at the right line.
class LoadedConfig {
 public:
  const config::RunConfig& config() const { return config_; }
  config::RunConfig* mutable_config() { return &config_; }
  const std::string& file() const { return file_; }

  // "file:line:col: path: message" for a field path like "cluster.process[1].role";
  // falls back to the nearest written parent, then to the file alone.
  std::string Describe(const std::string& field_path, const std::string& message) const;
  [[noreturn]] void Fail(const std::string& field_path, const std::string& message) const;

 private:
  friend LoadedConfig ParseRunConfig(const std::string& text, const std::string& file);
  config::RunConfig config_;
  std::string file_;
  std::map<std::string, std::pair<int, int>> locations_;  // path -> (line, col), 1-based
};

// Parses and validates; throws ConfigError.
LoadedConfig ParseRunConfig(const std::string& text, const std::string& file);
LoadedConfig LoadRunConfig(const std::string& path);

// The repository root: $MTQ_ROOT if set, else the source tree this was built from.
std::string RepoRoot();
// Relative paths are taken relative to the repository root.
std::string ResolveRepoPath(const std::string& path);

// "10.0.0.1:11811" or "mtq-discovery.default.svc:11811": an IPv4 address or
// a host name (resolved where it is used), and a port (1-65535).
// An IPv4 address ("10.0.0.2") or a host name ("mtq-replay").
bool IsHostAddress(const std::string& host);
struct HostPort {
  std::string ip;
  uint16_t port = 0;
};
bool ParseHostPort(const std::string& text, HostPort* out);

// Processes of `role` in the cluster layout.
int RoleCount(const config::ClusterConfig& cluster, const std::string& role);

// The roles a cluster may contain.
bool IsKnownRole(const std::string& role);

// The binary that runs `role` under `cfg` ("mtq-learner", ...): a single
// life's actor (actor.single_life) is mtq-life-actor. The launcher reads it
// from `mtq-config cluster`.
std::string RoleBinary(const config::RunConfig& cfg, const std::string& role);

}  // namespace mtq

#endif  // MTQ_CORE_CONFIG_H_
