#include "core/cli.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

namespace mtq {

// The flags are declared on a CLI::App (Debian's libcli11-dev) when parsing,
// so that FlagParser stays copyable and its declarations cheap.
FlagParser::FlagParser(std::string program, std::string description)
    : program_(std::move(program)), description_(std::move(description)) {}

void FlagParser::AddString(const std::string& name, std::string* value, const std::string& help) {
  flags_.push_back({name, help, *value, false, [value, name, help](CLI::App* app) {
                      app->add_option("--" + name, *value, help)->capture_default_str();
                    }});
}

void FlagParser::AddInt(const std::string& name, int64_t* value, const std::string& help) {
  flags_.push_back({name, help, std::to_string(*value), false, [value, name, help](CLI::App* app) {
                      app->add_option("--" + name, *value, help)->capture_default_str();
                    }});
}

void FlagParser::AddUint(const std::string& name, uint32_t* value, const std::string& help) {
  flags_.push_back({name, help, std::to_string(*value), false, [value, name, help](CLI::App* app) {
                      app->add_option("--" + name, *value, help)
                          ->capture_default_str()
                          ->check(CLI::Range(uint32_t{0}, UINT32_MAX));
                    }});
}

void FlagParser::AddDouble(const std::string& name, double* value, const std::string& help) {
  std::ostringstream def;
  def << *value;
  flags_.push_back({name, help, def.str(), false, [value, name, help](CLI::App* app) {
                      app->add_option("--" + name, *value, help)->capture_default_str();
                    }});
}

void FlagParser::AddBool(const std::string& name, bool* value, const std::string& help) {
  flags_.push_back(
      {name, help, *value ? "true" : "false", true,
       [value, name, help](CLI::App* app) { app->add_flag("--" + name, *value, help); }});
}

bool FlagParser::Parse(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return Parse(args);
}

bool FlagParser::Parse(const std::vector<std::string>& args) {
  CLI::App app(description_, program_);
  UseLastOfRepeatedFlags(&app);
  for (const Flag& f : flags_) f.declare(&app);
  positional_.clear();
  app.add_option("positional", positional_, "positional arguments")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << Usage();
    return false;
  } catch (const CLI::ParseError& e) {
    throw FlagError(std::string(e.what()) + " (see " + program_ + " --help)");
  }
  return true;
}

std::string FlagParser::Usage() const {
  std::ostringstream os;
  os << "Usage: " << program_ << " [flags]\n" << description_ << "\n\nFlags:\n";
  for (const Flag& f : flags_) {
    os << "  --" << f.name << (f.is_bool ? "" : " VALUE") << "\n      " << f.help;
    if (!f.default_text.empty()) os << " (default: " << f.default_text << ")";
    os << "\n";
  }
  os << "  --help\n      print this help\n";
  return os.str();
}

void UseLastOfRepeatedFlags(CLI::App* app) {
  app->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app->exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

void CommonFlags::Register(FlagParser* parser) {
  parser->AddString("config", &config, "run config, Protobuf text format (.pbtxt)");
  parser->AddString("run-dir", &run_dir, "run folder for logs, metrics, checkpoints, datasets");
  parser->AddUint("id", &id, "process id within its role");
  parser->AddString("log-level", &log_level, "trace|debug|info|warn|error|critical|off");
  parser->AddInt("participant-id", &participant_id,
                 "DDS participant id on this host, 0-119 (the launcher gives every start a fresh "
                 "one); -1: the lowest free");
}

}  // namespace mtq
