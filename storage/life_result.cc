#include "single_life/result.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "actor/tasks/task.h"
#include "core/atomic_file.h"
#include "core/json.h"

namespace mtq::single_life {

LifeResult BeginLife(const mtq::tasks::Task& task, Method m, bool mask_goal, uint64_t seed) {
  LifeResult r;
  r.task = task.name();
  r.method = m;
  r.mask_goal = mask_goal;
  r.seed = seed;
  r.object = task.layout().object;
  r.goal = task.info().goal;
  RecordTcp(task, &r);
  return r;
}

void RecordTcp(const mtq::tasks::Task& task, LifeResult* r) {
  const auto tcp = task.info().tcp;
  r->trajectory.push_back(
      {static_cast<float>(tcp[0]), static_cast<float>(tcp[1]), static_cast<float>(tcp[2])});
}

using SL = mtq::config::SingleLifeConfig;

std::string MethodName(Method m) {
  switch (m) {
    case SL::MT_QWALE:
      return "mt-qwale";
    case SL::MT_SAC_FINETUNE:
      return "mt-sac-finetune";
    case SL::MT_SAC_FROZEN:
      return "mt-sac-frozen";
    case SL::QWALE_SINGLE_TASK:
      return "qwale-single-task";
    case SL::MT_QWALE_ENV_REWARD:
      return "mt-qwale-env-reward";
  }
  return "unknown";
}

bool ParseMethod(const std::string& name, Method* m) {
  // Every value of the proto enum, so a new method needs only its MethodName case.
  for (int i = SL::Method_MIN; i <= SL::Method_MAX; ++i) {
    if (!SL::Method_IsValid(i)) continue;
    const Method c = static_cast<Method>(i);
    if (name == MethodName(c) || name == SL::Method_Name(c)) {
      *m = c;
      return true;
    }
  }
  return false;
}

bool UsesDiscriminator(Method m) {
  return m == SL::MT_QWALE || m == SL::QWALE_SINGLE_TASK || m == SL::MT_QWALE_ENV_REWARD;
}

bool AddsEnvReward(Method m, const SL& sl) {
  return m == SL::MT_QWALE_ENV_REWARD || sl.add_env_reward();
}

std::string ResultKey(const std::string& task, Method m, bool mask_goal, uint64_t seed) {
  return task + "|" + MethodName(m) + "|" + (mask_goal ? "on" : "off") + "|" + std::to_string(seed);
}

namespace {
// The value of "key": a string (unquoted) or a bare number; "" if absent.
std::string Field(const std::string& line, const std::string& key) {
  const std::string pat = "\"" + key + "\":";
  const size_t p = line.find(pat);
  if (p == std::string::npos) return "";
  size_t b = p + pat.size();
  if (b < line.size() && line[b] == '"') {
    const size_t e = line.find('"', b + 1);
    return e == std::string::npos ? "" : line.substr(b + 1, e - b - 1);
  }
  size_t e = b;
  while (e < line.size() && line[e] != ',' && line[e] != '}') ++e;
  return line.substr(b, e - b);
}

// One JSON object, whole: brackets balance outside strings and the last
// bracket closes the first. A row a kill cut short is not.
bool IsWholeObject(const std::string& line) {
  size_t end = line.find_last_not_of(" \t\r\n");
  if (line.empty() || line[0] != '{' || end == std::string::npos || line[end] != '}') return false;
  int depth = 0;
  bool in_string = false, escaped = false;
  for (size_t i = 0; i <= end; ++i) {
    const char c = line[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      if (--depth < 0) return false;
      if (depth == 0 && i != end) return false;
    }
  }
  return depth == 0 && !in_string;
}
}  // namespace

std::string ResultKey(const std::string& line) {
  if (!IsWholeObject(line)) return "";
  const std::string t = Field(line, "task"), m = Field(line, "method"), k = Field(line, "masking"),
                    s = Field(line, "seed");
  if (t.empty() || m.empty() || k.empty() || s.empty()) return "";
  return t + "|" + m + "|" + k + "|" + s;
}

std::string AppendResultLine(const std::string& path, const std::string& json) {
  const int fd = ::open(path.c_str(), O_RDWR | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot open " + path + ": " + std::strerror(errno);
  std::string text;
  struct stat st {};
  char last = '\n';
  if (::fstat(fd, &st) == 0 && st.st_size > 0 && ::pread(fd, &last, 1, st.st_size - 1) == 1 &&
      last != '\n') {
    text = "\n";  // the cut row stays a line of its own, which readers skip
  }
  text += json;
  text += '\n';
  std::string error;
  if (!mtq::WriteAll(fd, text)) error = "cannot append to " + path + ": " + std::strerror(errno);
  if (::close(fd) != 0 && error.empty())
    error = "cannot close " + path + ": " + std::strerror(errno);
  return error;
}

std::string ResultJson(const LifeResult& r) {
  mtq::JsonObject j;
  j.Add("task", r.task)
      .Add("task_id", mtq::tasks::TaskId(r.task))
      .Add("method", MethodName(r.method))
      .Add("masking", r.mask_goal ? "on" : "off")
      .Add("seed", r.seed)
      .Add("success", r.success)
      .Add("steps", r.steps);
  if (r.success)
    j.Add("steps_to_success", r.steps);
  else
    j.AddRaw("steps_to_success", "null");
  j.Add("wall_s", r.wall_s)
      .Add("unstable", r.unstable)
      .Add("sac_updates", r.sac_updates)
      .Add("disc_updates", r.disc_updates)
      .Add("mean_train_reward", r.mean_train_reward)
      .Add("last_disc_loss", r.last_disc_loss)
      .AddArray("object", std::vector<double>(r.object.begin(), r.object.end()))
      .AddArray("goal", std::vector<double>(r.goal.begin(), r.goal.end()));
  std::ostringstream t;
  t << '[';
  char buf[64];
  for (size_t i = 0; i < r.trajectory.size(); ++i) {
    const auto& p = r.trajectory[i];
    std::snprintf(buf, sizeof buf, "%s[%.4f,%.4f,%.4f]", i ? "," : "", p[0], p[1], p[2]);
    t << buf;
  }
  t << ']';
  j.AddRaw("trajectory", t.str());
  return j.str();
}

}  // namespace mtq::single_life
