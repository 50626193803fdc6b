// mtq-config: validates a run config and prints what the launcher needs.
//   mtq-config --config run.pbtxt check     exit 2 with file:line:field on error
//   mtq-config --config run.pbtxt cluster   the process list as JSON
#include <iostream>

#include "core/config.h"
#include "core/json.h"

int main(int argc, char** argv) {
  std::string path, command = "check";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config" && i + 1 < argc) {
      path = argv[++i];
    } else if (a == "--help") {
      std::cout << "Usage: mtq-config --config FILE [check|cluster]\n";
      return 0;
    } else if (a.rfind("--", 0) != 0) {
      command = a;
    } else {
      std::cerr << "mtq-config: unknown flag " << a << "\n";
      return 2;
    }
  }
  if (path.empty()) {
    std::cerr << "mtq-config: --config is required\n";
    return 2;
  }
  try {
    const mtq::LoadedConfig loaded = mtq::LoadRunConfig(path);
    const auto& cfg = loaded.config();
    if (command == "check") {
      std::cout << path << ": ok\n";
      return 0;
    }
    if (command != "cluster") {
      std::cerr << "mtq-config: unknown command " << command << "\n";
      return 2;
    }
    mtq::Json processes = mtq::Json::array();
    for (const auto& p : cfg.cluster().process())
      processes.push_back({{"role", p.role()}, {"id", p.id()}, {"host", p.host()}});
    std::cout << mtq::JsonText(mtq::Json{{"run_id", cfg.run_id()},
                                         {"domain_id", cfg.dds().domain_id()},
                                         {"process", processes}})
              << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mtq-config: " << e.what() << "\n";
    return 2;
  }
}
