// The mtqwale task suite: Meta-World v2 manipulation tasks on our own MuJoCo
// scenes (tasks/assets/*.xml). One Task owns one mjModel/mjData; the common
// base class does the control, reset, observation and instability handling,
// and each task file (tasks/<task>.cc) defines only its layout,
// observed object, reward, success and scripted expert.
#ifndef MTQ_TASKS_TASK_H_
#define MTQ_TASKS_TASK_H_

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <mujoco/mujoco.h>

#include "core/batch.h"

namespace mtq::config {
class EnvConfig;
}

namespace mtq::tasks {

using Vec3 = std::array<double, 3>;

// Meta-World constants shared by all tasks.
inline constexpr double kTimestep = 0.0025;        // s, checked against the scene
inline constexpr int kFrameSkip = 5;               // mj_step calls per env step
inline constexpr int kResetIterations = 50;        // (mocap = init, open, 5 substeps)
inline constexpr double kActionScale = 1.0 / 100;  // mocap delta per unit action
inline constexpr Vec3 kMocapLow{-0.5, 0.40, 0.05};
inline constexpr Vec3 kMocapHigh{0.5, 1.0, 0.5};
// Extent of the table top (z = 0) in every scene.
inline constexpr double kTableXMin = -0.7, kTableXMax = 0.7;
inline constexpr double kTableYMin = 0.15, kTableYMax = 1.15;

// Where Reset puts the objects.
enum class LayoutKind {
  kNominal,    // the training layout, or within novelty_radius of it when > 0
  kMetaWorld,  // a fresh draw from Meta-World v2's own ranges (TaskSpec) per seed
};

// The seed's single-life novelty: objects moved within 0.3 m of the training
// layout (TaskOptions::novelty_radius when a config leaves it at 0).
inline constexpr float kSeedNoveltyRadius = 0.3f;

// Which stream of novelty layouts a seed draws from. The single lives (and
// their screen) draw from a salt of their own; everything else (training
// actors, mtq-eval --layout novelty, ablations, mtq-tasks) from another, so
// no layout used to train, evaluate or select a prior is a life's, whatever
// the seeds.
enum class LayoutStream {
  kOther,  // the default: never a life's layout
  kLife,   // single_life::LifeTaskOptions alone
};

struct TaskOptions {
  LayoutKind layout = LayoutKind::kNominal;
  LayoutStream stream = LayoutStream::kOther;  // novelty layouts only
  // kNominal only. 0 = fixed training layout; r > 0 = objects (and the goal
  // where it is free) moved uniformly within r of the training position, on
  // the table and reachable.
  float novelty_radius = 0;
  bool mask_goal = false;       // zero obs[36:39]
  int max_episode_steps = 500;  // StepResult.truncated when reached
  float gravity_scale = 1, friction_scale = 1, mass_scale = 1;
  std::array<float, 3> wind = {0, 0, 0};  // constant force on the task object (N)
};

// EnvConfig -> TaskOptions (dynamics included). Throws std::invalid_argument
// when dynamics.wind has a size other than 0 or 3.
TaskOptions OptionsFromConfig(const mtq::config::EnvConfig& config);

using Action = std::array<float, kActDim>;
using Observation = std::array<float, kObsDim>;

struct StepResult {
  float reward = 0;        // in [0, 10]
  bool success = false;    // the task's success test at this step
  bool truncated = false;  // episode over: max_episode_steps reached or unstable
  bool unstable = false;   // MuJoCo reported an instability; physics was reset
};

struct Info {
  std::array<double, 3> tcp{}, object{}, goal{};  // goal is the true goal even when masked
  bool success = false;
  bool unstable = false;
  bool truncated = false;
  int steps = 0;
  float reward = 0;
  std::string warning;  // MuJoCo warning that ended the episode, "" if none
};

// An axis-aligned box [lo, hi].
struct Box {
  Vec3 lo{}, hi{};
  bool Contains(const Vec3& p) const;
};

// Where a task's things are for one episode: the object (free object, or the
// base of a fixture such as the window frame) and the goal.
struct Layout {
  Vec3 object{};
  Vec3 goal{};
};

// Static description of a task, given by each task file.
struct TaskSpec {
  std::string name;
  std::string scene;            // file under tasks/assets
  Vec3 hand_init{};             // initial mocap / hand position
  Box object_range;             // Meta-World's sampling box for the object
  bool free_goal = false;       // goal sampled independently of the object
  Box goal_range;               // Meta-World's goal box (free goals only)
  bool goal_in_3d = false;      // novelty moves a free goal in a ball (else a disc)
  double min_goal_dist_xy = 0;  // resample while |object - goal|_xy is smaller
  Box object_region;            // feasible object positions under novelty
  Box goal_region;              // feasible goal positions under novelty
  std::string object_body;      // moving task body: wind, mass scale, quaternion
  std::string object_site;      // observed position ("" = object_body position)
};

// One MuJoCo scene. Not thread-safe; use one Task per thread.
class Task {
 public:
  virtual ~Task();
  Task(const Task&) = delete;
  Task& operator=(const Task&) = delete;

  const std::string& name() const { return spec_.name; }
  int id() const { return id_; }
  const TaskSpec& spec() const { return spec_; }
  const TaskOptions& options() const { return options_; }

  // Starts an episode in SampleLayout(seed). Then 50 reset iterations of the hand.
  void Reset(uint64_t seed);
  // One env step (frame_skip substeps). Actions are clipped to [-1, 1].
  // Throws std::invalid_argument on NaN/inf (nothing reaches the physics) and
  // std::logic_error when stepping an episode that has ended (truncated).
  StepResult Step(const Action& action);

  const Observation& observation() const { return obs_; }
  Info info() const;
  int steps() const { return steps_; }
  const Layout& layout() const { return layout_; }
  const Layout& training_layout() const { return training_; }
  // The layout Reset(seed) uses: the training layout, a novelty sample or a
  // draw from Meta-World's ranges (options().layout).
  Layout SampleLayout(uint64_t seed) const;

  // Raw access (benchmark, tests).
  const mjModel* model() const { return model_.get(); }
  mjData* data() { return data_.get(); }

  // Directory of the MJCF scenes: $MTQ_ROOT/tasks/assets, else the source tree.
  static std::string AssetDir();

  // Called once by the registry after construction: samples the training
  // layout and resets with seed 0.
  void Initialize();

 protected:
  Task(int id, TaskSpec spec, const TaskOptions& options);

  // Goal of a layout whose object has been placed: fixtures derive it from
  // the base, free goals return l.goal (push replaces z).
  virtual Vec3 GoalFor(const Layout& l) const { return l.goal; }
  // What a moved layout must also satisfy beyond the spec's boxes (the door's
  // handle clear of the hand's start, the peg beside its box).
  virtual bool LayoutFits(const Layout&) const { return true; }
  // Writes the layout into the model/state (body_pos, qpos), after mj_resetData.
  virtual void Place(const Layout& l) = 0;
  // Called at the end of Reset, after the initial quantities are recorded.
  virtual void OnReset() {}
  // Reward in [0, 10] and success, from the current state (obs_ is updated).
  virtual double Reward(const Action& a, bool* success) = 0;

  // Helpers for the task files.
  int BodyId(const char* name) const;
  int SiteId(const char* name) const;
  int JointQposAdr(const char* name) const;
  Vec3 SitePos(int site) const;
  Vec3 LeftPad() const { return SitePos(left_pad_); }
  Vec3 RightPad() const { return SitePos(right_pad_); }
  double GripperOpening() const { return obs_[3]; }
  // The second half of Meta-World's _gripper_caging_reward (xz_thresh 0.005,
  // high density), given the task's own y caging: the TCP over the object in
  // x-z (margin: the episode start's x-z distance less the threshold),
  // gripping once caged, averaged with the caging.
  double CagedGrasp(double y_caging, float grip_action) const;
  void SetGoalMarker(const Vec3& goal);

  // State the rewards read; tcp_ and obj_ are refreshed every step.
  Vec3 tcp_{}, obj_{}, goal_{};
  Vec3 tcp_init_{}, obj_init_{}, left_pad_init_{}, right_pad_init_{};
  Layout layout_, training_;
  // Owned: freed however the constructor or the Task ends.
  struct ModelDeleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };
  std::unique_ptr<mjModel, ModelDeleter> model_;
  std::unique_ptr<mjData, DataDeleter> data_;

 private:
  bool Feasible(const Layout& l) const;
  // One draw from Meta-World's ranges (object_range, goal_range), redrawn
  // while a free goal is nearer than min_goal_dist_xy.
  Layout DrawFromRanges(std::mt19937_64& rng) const;
  void ApplyDynamics();
  void ReadFrame(float* frame);  // obs 0:18 of the current state
  int WarningCount() const;

  int id_;
  TaskSpec spec_;
  TaskOptions options_;
  int mocap_id_ = -1, hand_qpos_ = -1, r_qpos_ = -1, l_qpos_ = -1;
  int right_tip_ = -1, left_tip_ = -1, left_pad_ = -1, right_pad_ = -1;
  int object_body_ = -1, object_site_ = -1, goal_site_ = -1;
  Observation obs_{};
  int steps_ = 0;
  bool done_ = false, unstable_ = false, success_ = false;
  float reward_ = 0;
  int warnings_at_reset_ = 0;
  std::string warning_;
};

// Scripted expert: a proportional controller through phases, reading only
// the observation (it needs the goal visible).
class ScriptedPolicy {
 public:
  virtual ~ScriptedPolicy();
  virtual Action Act(const Observation& obs) = 0;
  virtual void Reset() {}
};

// Uniform random actions in [-1, 1]^4 from a seeded generator.
class RandomPolicy : public ScriptedPolicy {
 public:
  explicit RandomPolicy(uint64_t seed) : rng_(seed) {}
  Action Act(const Observation& obs) override;
  void Seed(uint64_t seed) { rng_.seed(seed); }

 private:
  std::mt19937_64 rng_;
};

// Registry. Task ids are the registry order:
// 0 pick-place, 1 window-open, 2 window-close, 3 drawer-open, 4 drawer-close,
// 5 push, 6 button-press-topdown, 7 reach, 8 door-open, 9 peg-insert-side.
// Unknown name: std::invalid_argument listing the valid names.
std::unique_ptr<Task> MakeTask(std::string_view name, const TaskOptions& options = {});
const std::vector<std::string>& TaskNames();
int TaskId(std::string_view name);               // -1 if unknown
const std::vector<std::string>& MtQwaleTasks();  // the seven of the mission (ids 0..6)
std::unique_ptr<ScriptedPolicy> MakeScriptedPolicy(std::string_view task_name);

// Uniform double in [0, 1) from a 64-bit generator (portable, unlike
// std::uniform_real_distribution).
inline double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace mtq::tasks

#endif  // MTQ_TASKS_TASK_H_
