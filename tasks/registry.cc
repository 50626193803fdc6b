// The task registry: one line per task; the line order is the task id.
#include <sstream>
#include <stdexcept>

#include "tasks/task.h"

// X(name, Symbol): the task file defines MakeSymbol and MakeSymbolPolicy.
#define MTQ_TASK_LIST(X)                        \
  X("pick-place", PickPlace)                    \
  X("window-open", WindowOpen)                  \
  X("window-close", WindowClose)                \
  X("drawer-open", DrawerOpen)                  \
  X("drawer-close", DrawerClose)                \
  X("push", Push)                               \
  X("button-press-topdown", ButtonPressTopdown) \
  X("reach", Reach)                             \
  X("door-open", DoorOpen)                      \
  X("peg-insert-side", PegInsertSide)

namespace mtq::tasks {
namespace internal {
#define MTQ_DECLARE(name, Symbol)                                         \
  std::unique_ptr<Task> Make##Symbol(int id, const TaskOptions& options); \
  std::unique_ptr<ScriptedPolicy> Make##Symbol##Policy();
MTQ_TASK_LIST(MTQ_DECLARE)
#undef MTQ_DECLARE
}  // namespace internal

namespace {

struct Entry {
  const char* name;
  std::unique_ptr<Task> (*make)(int, const TaskOptions&);
  std::unique_ptr<ScriptedPolicy> (*policy)();
};

const Entry kEntries[] = {
#define MTQ_ENTRY(name, Symbol) {name, &internal::Make##Symbol, &internal::Make##Symbol##Policy},
    MTQ_TASK_LIST(MTQ_ENTRY)
#undef MTQ_ENTRY
};

std::string ValidNames() {
  std::ostringstream s;
  for (const Entry& e : kEntries) s << (&e == kEntries ? "" : ", ") << e.name;
  return s.str();
}

const Entry& Find(std::string_view name) {
  int id = TaskId(name);
  if (id < 0) {
    throw std::invalid_argument("unknown task '" + std::string(name) +
                                "'; valid tasks: " + ValidNames());
  }
  return kEntries[id];
}

}  // namespace

const std::vector<std::string>& TaskNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const Entry& e : kEntries) v.emplace_back(e.name);
    return v;
  }();
  return names;
}

int TaskId(std::string_view name) {
  for (int i = 0; i < static_cast<int>(std::size(kEntries)); ++i) {
    if (name == kEntries[i].name) return i;
  }
  return -1;
}

const std::vector<std::string>& MtQwaleTasks() {
  static const std::vector<std::string> names(TaskNames().begin(), TaskNames().begin() + 7);
  return names;
}

std::unique_ptr<Task> MakeTask(std::string_view name, const TaskOptions& options) {
  const Entry& e = Find(name);
  return e.make(TaskId(name), options);
}

std::unique_ptr<ScriptedPolicy> MakeScriptedPolicy(std::string_view task_name) {
  return Find(task_name).policy();
}

}  // namespace mtq::tasks
