// The single life's novelties: what changed between the world the prior was
// trained in and the one its single life runs in. A spec joins parts with
// '+': "layout" (objects, and free goals, moved within kSeedNoveltyRadius of
// the training layout: the seed's novelty) and one dynamics preset, KIND-X
// for any strength X:
//   gravity-X   gravity scaled by X, 0 < X <= 10 (the arm is mocap-driven: it
//               acts on the objects); gravity-0.5 and gravity-1.5 named
//   wind-X      a constant X newtons (0 < X <= 100) in the table plane at 45
//               degrees on the task object; "wind" = wind-1
//   friction-X  every geom's friction scaled by X, 0 < X <= 10; friction-0.3
//   mass-X      the task object's mass and inertia scaled by X, 0 < X <= 100;
//               mass-3
// A spec without "layout" keeps the training layout, so that the dynamics
// alone are new.
#ifndef MTQ_TASKS_NOVELTY_H_
#define MTQ_TASKS_NOVELTY_H_

#include <string>
#include <vector>

#include "tasks/task.h"

namespace mtq::tasks {

inline constexpr char kSeedNovelty[] = "layout";

struct Novelty {
  bool moves_objects = false;
  std::string dynamics;  // a preset name, or "" for the training dynamics
};

// The named dynamics presets above (the five), in that order.
const std::vector<std::string>& DynamicsPresetNames();
// Throws std::invalid_argument naming the part it does not know and the choices.
Novelty ParseNovelty(const std::string& spec);
// The one spelling of spec ("mass-3+layout" -> "layout+mass-3"), so that a
// life's key and folder do not depend on the order written; throws as Parse.
std::string CanonicalNovelty(const std::string& spec);
// Sets the preset's dynamics on `options` (over what the config gave), or throws
// std::invalid_argument for an unknown kind or a strength out of its range.
void ApplyDynamicsPreset(const std::string& name, TaskOptions* options);
// The layout and dynamics of `spec` on options made from the run's EnvConfig:
// moved within options->novelty_radius (kSeedNoveltyRadius when that is 0), or
// the training layout.
void ApplyNovelty(const std::string& spec, TaskOptions* options);

}  // namespace mtq::tasks

#endif  // MTQ_TASKS_NOVELTY_H_
