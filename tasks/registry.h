// Internal: how the registry builds a task (registry.cc holds the list).
#ifndef MTQ_TASKS_REGISTRY_H_
#define MTQ_TASKS_REGISTRY_H_

#include <memory>

#include "tasks/task.h"

namespace mtq::tasks::internal {

// Constructs a T(id, options), samples its training layout and resets it.
template <class T>
std::unique_ptr<Task> Create(int id, const TaskOptions& options) {
  std::unique_ptr<T> t(new T(id, options));
  t->Initialize();
  return t;
}

}  // namespace mtq::tasks::internal

#endif  // MTQ_TASKS_REGISTRY_H_
