#include "core/cli.h"

#include <cerrno>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace mtq {
namespace {

int64_t ParseInt(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0) {
    throw FlagError("--" + flag + ": expected an integer, got '" + text + "'");
  }
  return v;
}

double ParseDouble(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0) {
    throw FlagError("--" + flag + ": expected a number, got '" + text + "'");
  }
  return v;
}

}  // namespace

FlagParser::FlagParser(std::string program, std::string description)
    : program_(std::move(program)), description_(std::move(description)) {}

void FlagParser::AddString(const std::string& name, std::string* value, const std::string& help) {
  flags_.push_back({name, help, *value, false, [value](const std::string& s) { *value = s; }});
}

void FlagParser::AddInt(const std::string& name, int64_t* value, const std::string& help) {
  flags_.push_back({name, help, std::to_string(*value), false,
                    [value, name](const std::string& s) { *value = ParseInt(name, s); }});
}

void FlagParser::AddUint(const std::string& name, uint32_t* value, const std::string& help) {
  flags_.push_back({name, help, std::to_string(*value), false, [value, name](const std::string& s) {
                      const int64_t v = ParseInt(name, s);
                      if (v < 0 || v > 0xffffffffLL) {
                        throw FlagError("--" + name + ": out of range: " + s);
                      }
                      *value = static_cast<uint32_t>(v);
                    }});
}

void FlagParser::AddDouble(const std::string& name, double* value, const std::string& help) {
  std::ostringstream def;
  def << *value;
  flags_.push_back({name, help, def.str(), false,
                    [value, name](const std::string& s) { *value = ParseDouble(name, s); }});
}

void FlagParser::AddBool(const std::string& name, bool* value, const std::string& help) {
  flags_.push_back(
      {name, help, *value ? "true" : "false", true, [value, name](const std::string& s) {
         if (s == "true" || s == "1" || s.empty()) {
           *value = true;
         } else if (s == "false" || s == "0") {
           *value = false;
         } else {
           throw FlagError("--" + name + ": expected true or false, got '" + s + "'");
         }
       }});
}

const FlagParser::Flag* FlagParser::Find(const std::string& name) const {
  for (const Flag& f : flags_) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

bool FlagParser::Parse(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return Parse(args);
}

bool FlagParser::Parse(const std::vector<std::string>& args) {
  positional_.clear();
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << Usage();
      return false;
    }
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::string value;
    bool has_value = false;
    const size_t eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    const Flag* flag = Find(name);
    if (flag == nullptr) {
      throw FlagError("unknown flag --" + name + " (see " + program_ + " --help)");
    }
    if (!has_value && !flag->is_bool) {
      if (i + 1 >= args.size()) throw FlagError("--" + name + " needs a value");
      value = args[++i];
    }
    flag->set(value);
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

void CommonFlags::Register(FlagParser* parser) {
  parser->AddString("config", &config, "run config, Protobuf text format (.pbtxt)");
  parser->AddString("run-dir", &run_dir, "run folder for logs, metrics, checkpoints, datasets");
  parser->AddUint("id", &id, "process id within its role");
  parser->AddString("log-level", &log_level, "trace|debug|info|warn|error|critical|off");
}

}  // namespace mtq
