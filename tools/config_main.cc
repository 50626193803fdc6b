// mtq-config: validates a run config and prints what the launcher needs.
//   mtq-config --config run.pbtxt check     exit 2 with file:line:field on error
//   mtq-config --config run.pbtxt cluster   the process list as JSON
//   mtq-config --config run.pbtxt json      every field, defaults included, as JSON
//                                           (proto field names), for scripts
//   mtq-config --config run.pbtxt secured --security-dir D
//                                           the config with dds.security on in D,
//                                           as Protobuf text (a run's own CA: `mtq up`)
#include <CLI/CLI.hpp>
#include <iostream>

#include <google/protobuf/text_format.h>
#include <google/protobuf/util/json_util.h>

#include "core/cli.h"
#include "core/config.h"
#include "core/json.h"

int main(int argc, char** argv) {
  CLI::App app("Validates a run config and prints what the launcher needs.", "mtq-config");
  std::string path, command = "check", security_dir;
  mtq::UseLastOfRepeatedFlags(&app);
  app.add_option("--config", path, "run config, Protobuf text format (.pbtxt)")->required();
  app.add_option("command", command,
                 "check: validate; cluster: the process list as JSON; json: the whole config; "
                 "secured: the config with dds.security on in --security-dir")
      ->check(CLI::IsMember({"check", "cluster", "json", "secured"}))
      ->capture_default_str();
  app.add_option("--security-dir", security_dir, "secured: the run's security folder");
  if (const auto exit_code = mtq::ParseCommandLine(&app, argc, argv)) return *exit_code;
  try {
    const mtq::LoadedConfig loaded = mtq::LoadRunConfig(path);
    const auto& cfg = loaded.config();
    if (command == "check") {
      std::cout << path << ": ok\n";
      return 0;
    }
    if (command == "secured") {
      if (security_dir.empty()) throw std::runtime_error("secured needs --security-dir");
      mtq::config::RunConfig secured = cfg;
      secured.mutable_dds()->mutable_security()->set_enabled(true);
      secured.mutable_dds()->mutable_security()->set_dir(security_dir);
      std::string text;
      if (!google::protobuf::TextFormat::PrintToString(secured, &text))
        throw std::runtime_error("could not print the config");
      std::cout << "# " << path << " with this run's own DDS Security (written by launch/mtq up)\n"
                << text;
      return 0;
    }
    if (command == "json") {
      google::protobuf::util::JsonPrintOptions options;
      options.always_print_primitive_fields = true;
      options.preserve_proto_field_names = true;
      std::string text;
      const auto status = google::protobuf::util::MessageToJsonString(cfg, &text, options);
      if (!status.ok()) throw std::runtime_error(status.ToString());
      std::cout << text << "\n";
      return 0;
    }
    mtq::Json processes = mtq::Json::array();
    for (const auto& p : cfg.cluster().process()) {
      mtq::Json entry = {{"role", p.role()},
                         {"id", p.id()},
                         {"host", p.host()},
                         {"binary", mtq::RoleBinary(cfg, p.role())}};
      // A discovery server listens where dds.discovery.servers[id] says (checked).
      if (p.role() == "discovery") entry["listen"] = cfg.dds().discovery().servers(p.id());
      processes.push_back(entry);
    }
    std::cout << mtq::JsonText(mtq::Json{{"run_id", cfg.run_id()},
                                         {"domain_id", cfg.dds().domain_id()},
                                         {"discovery", mtq::config::DdsDiscovery::Mode_Name(
                                                           cfg.dds().discovery().mode())},
                                         {"secured", cfg.dds().security().enabled()},
                                         {"insecure_network", cfg.dds().insecure_network()},
                                         {"process", processes}})
              << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mtq-config: " << e.what() << "\n";
    return 2;
  }
}
