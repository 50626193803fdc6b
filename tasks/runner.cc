#include "tasks/runner.h"

#include <algorithm>
#include <climits>
#include <vector>

#include "core/cpu_time.h"

namespace mtq::tasks {

EvalResult Evaluate(std::string_view name, PolicyKind kind, int episodes, uint64_t seed,
                    const TaskOptions& options, bool stop_on_success) {
  EvalResult r;
  r.task = std::string(name);
  r.episodes = episodes;
  auto task = MakeTask(name, options);
  std::unique_ptr<ScriptedPolicy> scripted;
  if (kind == PolicyKind::kScripted) scripted = MakeScriptedPolicy(name);
  RandomPolicy random(seed);
  double total_return = 0, total_steps_to_success = 0;
  for (int e = 0; e < episodes; ++e) {
    const uint64_t s = seed + static_cast<uint64_t>(e);
    task->Reset(s);
    random.Seed(s * 0x9E3779B97F4A7C15ull + 17);
    ScriptedPolicy& policy = scripted ? *scripted : static_cast<ScriptedPolicy&>(random);
    policy.Reset();
    double ret = 0;
    int first_success = -1;
    for (;;) {
      const StepResult step = task->Step(policy.Act(task->observation()));
      ret += step.reward;
      if (step.success && first_success < 0) first_success = task->steps();
      if (step.unstable) ++r.unstable;
      if (step.truncated || (stop_on_success && first_success >= 0)) break;
    }
    total_return += ret;
    if (first_success >= 0) {
      ++r.successes;
      total_steps_to_success += first_success;
    }
  }
  if (episodes > 0) {
    r.success_rate = static_cast<double>(r.successes) / episodes;
    r.mean_return = total_return / episodes;
  }
  if (r.successes > 0) r.mean_steps_to_success = total_steps_to_success / r.successes;
  return r;
}

BenchResult Bench(std::string_view name, int steps, int repeats) {
  BenchResult b;
  b.task = std::string(name);
  b.steps = steps;
  TaskOptions options;
  options.max_episode_steps = INT_MAX;
  auto task = MakeTask(name, options);
  auto policy = MakeScriptedPolicy(name);
  const mjModel* m = task->model();

  // record the expert's actions and the controls they produce
  task->Reset(1);
  mjData* start = mj_makeData(m);
  mj_copyData(start, m, task->data());
  const int mocap = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, "mocap")];
  std::vector<Action> actions(steps);
  std::vector<mjtNum> controls(static_cast<size_t>(steps) * 5);
  for (int i = 0; i < steps; ++i) {
    actions[i] = policy->Act(task->observation());
    task->Step(actions[i]);
    const mjData* d = task->data();
    std::copy(d->mocap_pos + 3 * mocap, d->mocap_pos + 3 * mocap + 3, &controls[5 * i]);
    controls[5 * i + 3] = d->ctrl[0];
    controls[5 * i + 4] = d->ctrl[1];
  }

  // Timed in interleaved chunks of kChunk env steps, so that both loops see
  // the same machine load: before each chunk the raw data gets the env's
  // state, then the env steps the chunk and the raw loop replays it with the
  // recorded controls (bitwise the same physics). Thread CPU time; per chunk
  // the fastest of the repeats counts.
  constexpr int kChunk = 50;
  mjData* raw = mj_makeData(m);
  long contacts = 0;
  const int chunks = (steps + kChunk - 1) / kChunk;
  std::vector<double> env_min(chunks, 1e30), raw_min(chunks, 1e30);
  for (int rep = 0; rep < repeats; ++rep) {
    task->Reset(1);
    for (int c0 = 0; c0 < steps; c0 += kChunk) {
      const int c1 = std::min(steps, c0 + kChunk);
      mj_copyData(raw, m, task->data());
      const bool env_first = ((c0 / kChunk) + rep) % 2 == 0;
      for (int pass = 0; pass < 2; ++pass) {
        const double t0 = ThreadCpuSeconds();
        if ((pass == 0) == env_first) {
          for (int i = c0; i < c1; ++i) task->Step(actions[i]);
          env_min[c0 / kChunk] = std::min(env_min[c0 / kChunk], ThreadCpuSeconds() - t0);
        } else {
          for (int i = c0; i < c1; ++i) {
            const mjtNum* c = &controls[5 * i];
            raw->mocap_pos[3 * mocap] = c[0];
            raw->mocap_pos[3 * mocap + 1] = c[1];
            raw->mocap_pos[3 * mocap + 2] = c[2];
            raw->ctrl[0] = c[3];
            raw->ctrl[1] = c[4];
            for (int k = 0; k < kFrameSkip; ++k) mj_step(m, raw);
          }
          raw_min[c0 / kChunk] = std::min(raw_min[c0 / kChunk], ThreadCpuSeconds() - t0);
          contacts += raw->ncon;
        }
      }
    }
  }
  // per chunk the fastest of the repeats: robust to other load on the core
  double env_s = 0, raw_s = 0;
  for (int c = 0; c < chunks; ++c) env_s += env_min[c], raw_s += raw_min[c];
  b.env_steps_per_s = steps / env_s;
  b.raw_steps_per_s = steps / raw_s;
  b.ratio = b.env_steps_per_s / b.raw_steps_per_s;
  b.ncon_mean = static_cast<double>(contacts) / (repeats * ((steps + kChunk - 1) / kChunk));
  mj_deleteData(raw);
  mj_deleteData(start);
  return b;
}

LayoutCoverage NoveltyInsideRanges(std::string_view name, float radius, int samples) {
  TaskOptions o;
  o.novelty_radius = radius;
  auto task = MakeTask(name, o);
  const TaskSpec& spec = task->spec();
  // Ranges are boxes that may be flat in z (or x): a small slack keeps the
  // boundary in, as Meta-World's uniform draws include it.
  auto inside = [](const Box& b, const Vec3& p) {
    for (int i = 0; i < 3; ++i) {
      if (p[i] < b.lo[i] - 1e-9 || p[i] > b.hi[i] + 1e-9) return false;
    }
    return true;
  };
  auto distance = [](const Box& b, const Vec3& p) {
    double d2 = 0;
    for (int i = 0; i < 3; ++i) {
      const double d = std::max({b.lo[i] - p[i], 0.0, p[i] - b.hi[i]});
      d2 += d * d;
    }
    return std::sqrt(d2);
  };
  LayoutCoverage c;
  std::vector<double> dist;
  for (int s = 0; s < samples; ++s) {
    const Layout l = task->SampleLayout(static_cast<uint64_t>(s));
    dist.push_back(distance(spec.object_range, l.object));
    const bool obj = inside(spec.object_range, l.object);
    const bool goal = !spec.free_goal || inside(spec.goal_range, l.goal);
    c.object += obj;
    c.goal += goal;
    c.both += obj && goal;
  }
  c.object /= samples;
  c.goal /= samples;
  c.both /= samples;
  std::sort(dist.begin(), dist.end());
  c.object_distance_median = dist[dist.size() / 2];
  c.object_distance_p90 = dist[dist.size() * 9 / 10];
  return c;
}

}  // namespace mtq::tasks
