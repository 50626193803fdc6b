// Common task machinery: model loading, mocap control, reset, observation,
// instability detection and layout sampling.
#include "tasks/task.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "tasks/reward.h"

namespace mtq::tasks {
namespace {

// MuJoCo warnings that mean the simulation can no longer be trusted.
constexpr int kBadWarnings[] = {mjWARN_INERTIA, mjWARN_CONTACTFULL, mjWARN_CNSTRFULL,
                                mjWARN_BADQPOS, mjWARN_BADQVEL,     mjWARN_BADQACC,
                                mjWARN_BADCTRL};

// splitmix64: decorrelates (seed, task id) before seeding the generator.
uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double UniformIn(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

// Uniform offset in the disc (in_3d false) or ball of radius r.
Vec3 UniformOffset(std::mt19937_64& rng, double r, bool in_3d) {
  for (;;) {
    Vec3 v{2 * Uniform01(rng) - 1, 2 * Uniform01(rng) - 1, in_3d ? 2 * Uniform01(rng) - 1 : 0};
    if (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] <= 1) return {r * v[0], r * v[1], r * v[2]};
  }
}

double DistXY(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

void CheckOptions(const TaskOptions& o) {
  auto bad = [](const char* what) {
    throw std::invalid_argument(std::string("TaskOptions: invalid ") + what);
  };
  if (!std::isfinite(o.novelty_radius) || o.novelty_radius < 0) bad("novelty_radius (>= 0)");
  if (o.max_episode_steps < 1) bad("max_episode_steps (>= 1)");
  if (!std::isfinite(o.gravity_scale) || o.gravity_scale < 0) bad("gravity_scale (>= 0)");
  if (!std::isfinite(o.friction_scale) || o.friction_scale < 0) bad("friction_scale (>= 0)");
  if (!std::isfinite(o.mass_scale) || o.mass_scale <= 0) bad("mass_scale (> 0)");
  for (float w : o.wind) {
    if (!std::isfinite(w)) bad("wind (finite)");
  }
}

}  // namespace

bool Box::Contains(const Vec3& p) const {
  for (int i = 0; i < 3; ++i) {
    if (p[i] < lo[i] - 1e-12 || p[i] > hi[i] + 1e-12) return false;
  }
  return true;
}

std::string Task::AssetDir() {
  const char* root = std::getenv("MTQ_ROOT");
  std::string base = root && *root ? root :
#ifdef MTQ_SOURCE_ROOT
                                   MTQ_SOURCE_ROOT;
#else
                                   ".";
#endif
  return base + "/tasks/assets";
}

Task::Task(int id, TaskSpec spec, const TaskOptions& options)
    : id_(id), spec_(std::move(spec)), options_(options) {
  CheckOptions(options_);
  const std::string path = AssetDir() + "/" + spec_.scene;
  char error[1024] = "";
  model_.reset(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  if (!model_) {
    throw std::runtime_error("task " + spec_.name + ": cannot load " + path + ": " + error);
  }
  data_.reset(mj_makeData(model_.get()));
  if (!data_) throw std::runtime_error("task " + spec_.name + ": mj_makeData failed");
  if (model_->opt.timestep != kTimestep) {
    throw std::runtime_error("task " + spec_.name + ": scene timestep is not 0.0025");
  }
  mocap_id_ = model_->body_mocapid[BodyId("mocap")];
  hand_qpos_ = JointQposAdr("hand_free");
  r_qpos_ = JointQposAdr("r_close");
  l_qpos_ = JointQposAdr("l_close");
  right_tip_ = SiteId("rightEndEffector");
  left_tip_ = SiteId("leftEndEffector");
  right_pad_ = SiteId("rightpad");
  left_pad_ = SiteId("leftpad");
  goal_site_ = SiteId("goal");
  object_body_ = BodyId(spec_.object_body.c_str());
  object_site_ = spec_.object_site.empty() ? -1 : SiteId(spec_.object_site.c_str());
  if (model_->nu != 2 || mj_name2id(model_.get(), mjOBJ_ACTUATOR, "r_close") != 0 ||
      mj_name2id(model_.get(), mjOBJ_ACTUATOR, "l_close") != 1) {
    throw std::runtime_error("task " + spec_.name + ": expected actuators r_close, l_close");
  }
  ApplyDynamics();
}

Task::~Task() = default;

int Task::BodyId(const char* name) const {
  int id = mj_name2id(model_.get(), mjOBJ_BODY, name);
  if (id < 0) throw std::runtime_error("task " + spec_.name + ": no body " + name);
  return id;
}

int Task::SiteId(const char* name) const {
  int id = mj_name2id(model_.get(), mjOBJ_SITE, name);
  if (id < 0) throw std::runtime_error("task " + spec_.name + ": no site " + name);
  return id;
}

int Task::JointQposAdr(const char* name) const {
  int id = mj_name2id(model_.get(), mjOBJ_JOINT, name);
  if (id < 0) throw std::runtime_error("task " + spec_.name + ": no joint " + name);
  return model_->jnt_qposadr[id];
}

Vec3 Task::SitePos(int site) const {
  const mjtNum* p = data_->site_xpos + 3 * site;
  return {p[0], p[1], p[2]};
}

double Task::CagedGrasp(double y_caging, float grip_action) const {
  constexpr double kXzThresh = 0.005;
  const double xz_start = std::hypot(obj_init_[0] - tcp_init_[0], obj_init_[2] - tcp_init_[2]);
  const double xz_caging = reward::Tolerance(std::hypot(tcp_[0] - obj_[0], tcp_[2] - obj_[2]), 0,
                                             kXzThresh, xz_start - kXzThresh);
  const double caging = reward::Hamacher(y_caging, xz_caging);
  const double gripping = caging > 0.97 ? reward::Clip(grip_action, 0, 1) : 0.0;
  return (reward::Hamacher(caging, gripping) + caging) / 2;
}

void Task::SetGoalMarker(const Vec3& goal) {
  // the marker is a world site: its model position is its world position
  for (int i = 0; i < 3; ++i) model_->site_pos[3 * goal_site_ + i] = goal[i];
}

void Task::ApplyDynamics() {
  for (int i = 0; i < 3; ++i) model_->opt.gravity[i] *= options_.gravity_scale;
  for (int g = 0; g < model_->ngeom; ++g) {
    for (int k = 0; k < 3; ++k) model_->geom_friction[3 * g + k] *= options_.friction_scale;
  }
  model_->body_mass[object_body_] *= options_.mass_scale;
  for (int k = 0; k < 3; ++k) model_->body_inertia[3 * object_body_ + k] *= options_.mass_scale;
}

Layout Task::DrawFromRanges(std::mt19937_64& rng) const {
  Layout l;
  for (int tries = 0; tries < 100000; ++tries) {
    for (int i = 0; i < 3; ++i) {
      l.object[i] = UniformIn(rng, spec_.object_range.lo[i], spec_.object_range.hi[i]);
      if (spec_.free_goal) {
        l.goal[i] = UniformIn(rng, spec_.goal_range.lo[i], spec_.goal_range.hi[i]);
      }
    }
    l.goal = GoalFor(l);
    if (!spec_.free_goal || DistXY(l.object, l.goal) >= spec_.min_goal_dist_xy) break;
  }
  return l;
}

void Task::Initialize() {
  // the training layout: one draw from Meta-World's ranges, fixed per task
  std::mt19937_64 rng(1000 + id_);
  training_ = DrawFromRanges(rng);
  Reset(0);
}

bool Task::Feasible(const Layout& l) const {
  if (!spec_.object_region.Contains(l.object) || !LayoutFits(l)) return false;
  if (!spec_.free_goal) return true;
  return spec_.goal_region.Contains(l.goal) && DistXY(l.object, l.goal) >= spec_.min_goal_dist_xy;
}

Layout Task::SampleLayout(uint64_t seed) const {
  if (options_.layout == LayoutKind::kMetaWorld) {
    std::mt19937_64 rng(Mix(seed ^ Mix(static_cast<uint64_t>(id_) + 0x6d7772)));
    return DrawFromRanges(rng);
  }
  const double r = options_.novelty_radius;
  if (r <= 0) return training_;
  // The life stream keeps the salt every life row was drawn with.
  const uint64_t salt = options_.stream == LayoutStream::kLife ? 0x6d7471 : 0x6d7465766c;
  std::mt19937_64 rng(Mix(seed ^ Mix(static_cast<uint64_t>(id_) + salt)));
  for (int tries = 0; tries < 100000; ++tries) {
    Layout l = training_;
    const Vec3 d = UniformOffset(rng, r, false);
    for (int i = 0; i < 3; ++i) l.object[i] += d[i];
    if (spec_.free_goal) {
      const Vec3 g = UniformOffset(rng, r, spec_.goal_in_3d);
      for (int i = 0; i < 3; ++i) l.goal[i] += g[i];
    }
    l.goal = GoalFor(l);
    if (Feasible(l)) return l;
  }
  return training_;  // not reached for sane regions: the training layout is feasible
}

int Task::WarningCount() const {
  int n = 0;
  for (int w : kBadWarnings) n += data_->warning[w].number;
  return n;
}

void Task::ReadFrame(float* f) {
  const mjtNum* rt = data_->site_xpos + 3 * right_tip_;
  const mjtNum* lt = data_->site_xpos + 3 * left_tip_;
  double dist2 = 0;
  for (int i = 0; i < 3; ++i) {
    tcp_[i] = 0.5 * (rt[i] + lt[i]);
    dist2 += (rt[i] - lt[i]) * (rt[i] - lt[i]);
  }
  const mjtNum* op =
      object_site_ >= 0 ? data_->site_xpos + 3 * object_site_ : data_->xpos + 3 * object_body_;
  const mjtNum* oq = data_->xquat + 4 * object_body_;
  for (int i = 0; i < 3; ++i) {
    obj_[i] = op[i];
    f[i] = static_cast<float>(tcp_[i]);
    f[4 + i] = static_cast<float>(op[i]);
  }
  f[3] = static_cast<float>(std::clamp(std::sqrt(dist2) / 0.1, 0.0, 1.0));
  for (int i = 0; i < 4; ++i) f[7 + i] = static_cast<float>(oq[i]);  // w, x, y, z
  for (int i = 11; i < 18; ++i) f[i] = 0;                            // no second object
}

void Task::Reset(uint64_t seed) {
  layout_ = SampleLayout(seed);
  goal_ = layout_.goal;
  mj_resetData(model_.get(), data_.get());
  Place(layout_);
  SetGoalMarker(goal_);

  // hand at its initial position, fingers open
  const Vec3& h = spec_.hand_init;
  mjtNum* q = data_->qpos + hand_qpos_;
  q[0] = h[0], q[1] = h[1], q[2] = h[2], q[3] = 1, q[4] = q[5] = q[6] = 0;
  for (int i = 0; i < 3; ++i) data_->xfrc_applied[6 * object_body_ + i] = options_.wind[i];

  // Meta-World's _reset_hand: 50 x (mocap = init, gripper open, frame_skip)
  mjtNum* mp = data_->mocap_pos + 3 * mocap_id_;
  mjtNum* mq = data_->mocap_quat + 4 * mocap_id_;
  for (int it = 0; it < kResetIterations; ++it) {
    mp[0] = h[0], mp[1] = h[1], mp[2] = h[2];
    mq[0] = 1, mq[1] = mq[2] = mq[3] = 0;
    data_->ctrl[0] = -1, data_->ctrl[1] = 1;
    for (int k = 0; k < kFrameSkip; ++k) mj_step(model_.get(), data_.get());
  }

  steps_ = 0;
  reward_ = 0;
  success_ = false;
  warning_.clear();
  warnings_at_reset_ = 0;
  unstable_ = done_ = WarningCount() > 0;
  if (unstable_) warning_ = "unstable during reset";

  // current frame, previous frame = current frame, goal
  ReadFrame(obs_.data());
  std::copy(obs_.begin(), obs_.begin() + 18, obs_.begin() + 18);
  for (int i = 0; i < 3; ++i) {
    obs_[kGoalBegin + i] = options_.mask_goal ? 0.0f : static_cast<float>(goal_[i]);
  }
  tcp_init_ = tcp_;
  obj_init_ = obj_;
  left_pad_init_ = LeftPad();
  right_pad_init_ = RightPad();
  warnings_at_reset_ = WarningCount();
  OnReset();
}

StepResult Task::Step(const Action& action) {
  for (int i = 0; i < kActDim; ++i) {
    if (!std::isfinite(action[i])) {
      throw std::invalid_argument("task " + spec_.name + ": action[" + std::to_string(i) + "] is " +
                                  (std::isnan(action[i]) ? "NaN" : "inf") +
                                  "; actions must be finite");
    }
  }
  if (done_) {
    throw std::logic_error("task " + spec_.name + ": the episode has ended (" +
                           (unstable_ ? "unstable" : "max_episode_steps") + "); call Reset");
  }
  Action a;
  for (int i = 0; i < kActDim; ++i) a[i] = std::clamp(action[i], -1.0f, 1.0f);

  // mocap position delta, clipped to the workspace; orientation reset
  mjtNum* mp = data_->mocap_pos + 3 * mocap_id_;
  mjtNum* mq = data_->mocap_quat + 4 * mocap_id_;
  for (int i = 0; i < 3; ++i) {
    mp[i] = std::clamp(mp[i] + a[i] * kActionScale, kMocapLow[i], kMocapHigh[i]);
  }
  mq[0] = 1, mq[1] = mq[2] = mq[3] = 0;
  data_->ctrl[0] = a[3];
  data_->ctrl[1] = -a[3];
  for (int k = 0; k < kFrameSkip; ++k) mj_step(model_.get(), data_.get());

  StepResult r;
  if (WarningCount() != warnings_at_reset_) {
    // MuJoCo has reset the state: end the episode, keep the last observation
    for (int w : kBadWarnings) {
      if (data_->warning[w].number > 0) {
        warning_ = mju_warningText(w, data_->warning[w].lastinfo);
        break;
      }
    }
    unstable_ = done_ = true;
    success_ = false;
    reward_ = 0;
    r.truncated = r.unstable = true;
    ++steps_;
    return r;
  }

  std::copy(obs_.begin(), obs_.begin() + 18, obs_.begin() + 18);
  ReadFrame(obs_.data());
  bool success = false;
  const double reward = Reward(a, &success);
  reward_ = static_cast<float>(std::clamp(reward, 0.0, 10.0));
  success_ = success;
  ++steps_;
  done_ = steps_ >= options_.max_episode_steps;
  r.reward = reward_;
  r.success = success_;
  r.truncated = done_;
  return r;
}

Info Task::info() const {
  Info i;
  i.tcp = tcp_;
  i.object = obj_;
  i.goal = goal_;
  i.success = success_;
  i.unstable = unstable_;
  i.truncated = done_;
  i.steps = steps_;
  i.reward = reward_;
  i.warning = warning_;
  return i;
}

ScriptedPolicy::~ScriptedPolicy() = default;

Action RandomPolicy::Act(const Observation&) {
  Action a;
  for (float& x : a) x = static_cast<float>(2 * Uniform01(rng_) - 1);
  return a;
}

}  // namespace mtq::tasks
