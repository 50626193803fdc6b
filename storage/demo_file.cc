#include "storage/demo_file.h"

#include <filesystem>

#include <spdlog/spdlog.h>

namespace mtq::storage {

DemoFileResult EnsureDemoFile(const std::string& path, const std::vector<std::string>& task_names,
                              const tasks::TaskOptions& task_options,
                              const tasks::DemoOptions& options) {
  DemoFileResult result;
  if (std::filesystem::exists(path)) {
    ReadDatasetMeta(path);  // throws on a file that is not a dataset
    return result;
  }
  Batch all;
  DatasetMeta meta{{"source", "demonstrations"},
                   {"episodes_per_task", std::to_string(options.episodes)},
                   {"action_noise", std::to_string(options.action_noise)},
                   {"layout", task_options.layout == tasks::LayoutKind::kMetaWorld
                                  ? "metaworld"
                                  : "nominal r=" + std::to_string(task_options.novelty_radius)}};
  for (size_t t = 0; t < task_names.size(); ++t) {
    const tasks::DemoStats s =
        tasks::CollectDemonstrations(task_names[t], task_options, options, &all);
    result.per_task.push_back(s);
    meta["successes." + task_names[t]] = std::to_string(s.successes);
    spdlog::info("demonstrations: {} {} episodes, {} successful, {} transitions", task_names[t],
                 s.episodes, s.successes, s.transitions);
  }
  WriteDataset(path, all, meta);
  result.recorded = true;
  result.transitions = all.size;
  return result;
}

}  // namespace mtq::storage
