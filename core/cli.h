// The command line of every binary, on CLI11 (Debian's libcli11-dev), behind
// a small interface so that each main declares only its own flags.
//
//   mtq::FlagParser flags("mtq-learner", "MT-SAC learner");
//   mtq::CommonFlags common;
//   common.Register(&flags);
//   flags.AddInt("max-updates", &max_updates, "stop after N updates");
//   flags.Parse(argc, argv);  // throws mtq::FlagError
//
// Accepts "--name value" and "--name=value"; booleans take no value
// ("--json") or an explicit "--json=false".
#ifndef MTQ_CORE_CLI_H_
#define MTQ_CORE_CLI_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace mtq {

class FlagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FlagParser {
 public:
  FlagParser(std::string program, std::string description);

  void AddString(const std::string& name, std::string* value, const std::string& help);
  void AddInt(const std::string& name, int64_t* value, const std::string& help);
  void AddUint(const std::string& name, uint32_t* value, const std::string& help);
  void AddDouble(const std::string& name, double* value, const std::string& help);
  void AddBool(const std::string& name, bool* value, const std::string& help);

  // Parses argv[1..]; positional arguments are collected in positional().
  // Returns false when --help was given (usage already printed to stdout).
  bool Parse(int argc, char** argv);
  bool Parse(const std::vector<std::string>& args);

  const std::vector<std::string>& positional() const { return positional_; }
  std::string Usage() const;

 private:
  struct Flag {
    std::string name, help, default_text;
    bool is_bool = false;
    std::function<void(CLI::App*)> declare;  // adds the option to the parser
  };

  std::string program_, description_;
  std::vector<Flag> flags_;
  std::vector<std::string> positional_;
};

// For binaries that declare their own CLI11 app (subcommands, positional
// commands): a repeated flag takes its last value, as FlagParser's do.
void UseLastOfRepeatedFlags(CLI::App* app);
// Parses argv into `app`. Returns the exit code when the binary should stop:
// 0 after --help (printed on stdout), 2 after a usage error (on stderr).
std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv);

// The flags every process takes.
struct CommonFlags {
  std::string config;
  std::string run_dir = "runs/default";
  uint32_t id = 0;
  std::string log_level = "info";
  int64_t participant_id = -1;  // dds.participant_id for this process (-1: the config's)

  void Register(FlagParser* parser);
};

}  // namespace mtq

#endif  // MTQ_CORE_CLI_H_
