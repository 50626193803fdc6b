// The demonstrations file of a run: scripted-expert episodes recorded once
// (tasks::CollectDemonstrations) into a dataset file, loaded at every start
// of the replay server as its demo table.
#ifndef MTQ_STORAGE_DEMO_FILE_H_
#define MTQ_STORAGE_DEMO_FILE_H_

#include <string>
#include <vector>

#include "storage/dataset.h"
#include "tasks/demonstrations.h"

namespace mtq::storage {

struct DemoFileResult {
  bool recorded = false;                   // false: the file existed and was kept
  int64_t transitions = 0;                 // recorded only
  std::vector<tasks::DemoStats> per_task;  // recorded only
};

// Records options.episodes expert episodes of every task into `path`, unless a valid dataset is
// already there. The meta says what was recorded (tasks, episodes, layout, noise, successes).
// Throws DatasetError when an existing file is unreadable, std::invalid_argument
// on an unknown task.
DemoFileResult EnsureDemoFile(const std::string& path, const std::vector<std::string>& tasks,
                              const tasks::TaskOptions& task_options,
                              const tasks::DemoOptions& options);

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_DEMO_FILE_H_
