#include "storage/life_result.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/atomic_file.h"
#include "core/json.h"
#include "tasks/task.h"

namespace mtq::storage {

LifeResult BeginLife(const mtq::tasks::Task& task, Method m, bool mask_goal, uint64_t seed,
                     const std::string& novelty) {
  LifeResult r;
  r.task = task.name();
  r.novelty = novelty;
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
    case SL::MT_QWALE_UNIFORM_WEIGHTS:
      return "mt-qwale-uniform-weights";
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
  return m == SL::MT_QWALE || m == SL::QWALE_SINGLE_TASK || m == SL::MT_QWALE_ENV_REWARD ||
         m == SL::MT_QWALE_UNIFORM_WEIGHTS;
}

std::string RewardName(Method m, bool add_env_reward) {
  switch (m) {
    case SL::MT_SAC_FROZEN:
      return "none";
    case SL::MT_SAC_FINETUNE:
      return "env";
    case SL::MT_QWALE_ENV_REWARD:
      return "disc+unscaled-env";
    case SL::MT_QWALE:
    case SL::QWALE_SINGLE_TASK:
    case SL::MT_QWALE_UNIFORM_WEIGHTS:
      return add_env_reward ? "disc+env" : "disc";
  }
  return "unknown";
}

namespace {

// A discriminator-only life is another experiment than its method's default.
std::string RewardKeySuffix(const std::string& reward) { return reward == "disc" ? "|disc" : ""; }

// The key's last part: none for the seed's novelty (and rows written before
// novelties, which have none), so that their keys stay as they were.
std::string NoveltyKeySuffix(const std::string& novelty) {
  return novelty.empty() || novelty == mtq::tasks::kSeedNovelty ? "" : "|" + novelty;
}

// A frozen life on another action stream is another life than the screen's.
std::string SaltKeySuffix(uint64_t salt) { return salt == 0 ? "" : "|salt" + std::to_string(salt); }

}  // namespace

std::string ResultKey(const std::string& task, Method m, bool mask_goal, uint64_t seed,
                      const std::string& novelty, const std::string& reward, uint64_t action_salt) {
  return task + "|" + MethodName(m) + "|" + (mask_goal ? "on" : "off") + "|" +
         std::to_string(seed) + NoveltyKeySuffix(novelty) + RewardKeySuffix(reward) +
         SaltKeySuffix(action_salt);
}

std::string ResultKey(const std::string& line) {
  // A row a kill cut short does not parse: its life is redone.
  const Json row = ParseJson(line);
  if (!row.is_object()) return "";
  const auto text = [&](const char* key) -> std::string {
    const auto it = row.find(key);
    if (it == row.end()) return "";
    if (it->is_string()) return it->get<std::string>();
    if (it->is_number_unsigned()) return std::to_string(it->get<uint64_t>());
    return "";
  };
  const std::string t = text("task"), m = text("method"), k = text("masking"), s = text("seed");
  if (t.empty() || m.empty() || k.empty() || s.empty()) return "";
  const std::string salt = text("action_salt");
  return t + "|" + m + "|" + k + "|" + s + NoveltyKeySuffix(text("novelty")) +
         RewardKeySuffix(text("reward")) + SaltKeySuffix(salt.empty() ? 0 : std::stoull(salt));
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
  // Trajectory points to 0.1 mm: enough for the plots, a quarter of the bytes.
  const auto mm = [](float x) { return std::round(static_cast<double>(x) * 1e4) / 1e4; };
  Json trajectory = Json::array();
  for (const auto& p : r.trajectory) trajectory.push_back({mm(p[0]), mm(p[1]), mm(p[2])});
  const Json row{{"task", r.task},
                 {"task_id", mtq::tasks::TaskId(r.task)},
                 {"novelty", r.novelty},
                 {"method", MethodName(r.method)},
                 {"masking", r.mask_goal ? "on" : "off"},
                 {"seed", r.seed},
                 {"success", r.success},
                 {"steps", r.steps},
                 {"steps_to_success", r.success ? Json(r.steps) : Json(nullptr)},
                 {"wall_s", r.wall_s},
                 {"unstable", r.unstable},
                 {"sac_updates", r.sac_updates},
                 {"disc_updates", r.disc_updates},
                 {"mean_train_reward", r.mean_train_reward},
                 {"last_disc_loss", r.last_disc_loss},
                 {"reward_scale", r.reward_scale},
                 {"reward", r.reward},
                 {"max_steps", r.max_steps},
                 {"prior", r.prior},
                 {"action_salt", r.action_salt},
                 {"precision", r.precision},
                 {"object", r.object},
                 {"goal", r.goal},
                 {"trajectory", trajectory}};
  return JsonText(row);
}

}  // namespace mtq::storage
