#include "tasks/novelty.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace mtq::tasks {

namespace {

std::string Choices() {
  std::string s = kSeedNovelty;
  for (const auto& n : DynamicsPresetNames()) s += ", " + n;
  return s;
}

}  // namespace

const std::vector<std::string>& DynamicsPresetNames() {
  static const std::vector<std::string> names = {"gravity-0.5", "gravity-1.5", "wind",
                                                 "friction-0.3", "mass-3"};
  return names;
}

void ApplyDynamicsPreset(const std::string& name, TaskOptions* o) {
  if (name == "gravity-0.5") {
    o->gravity_scale = 0.5f;
  } else if (name == "gravity-1.5") {
    o->gravity_scale = 1.5f;
  } else if (name == "wind") {
    // 1 N at 45 degrees in the table plane: every task's slide axis (x for the
    // windows, y for the drawers, both for the puck) feels a share of it.
    o->wind = {0.7071f, -0.7071f, 0.f};
  } else if (name == "friction-0.3") {
    o->friction_scale = 0.3f;
  } else if (name == "mass-3") {
    o->mass_scale = 3.f;
  } else {
    throw std::invalid_argument("unknown dynamics '" + name + "' (one of " + Choices() + ")");
  }
}

Novelty ParseNovelty(const std::string& spec) {
  if (spec.empty())
    throw std::invalid_argument("empty novelty (one or more of " + Choices() + ", joined by '+')");
  Novelty n;
  std::stringstream ss(spec);
  std::string part;
  while (std::getline(ss, part, '+')) {
    if (part == kSeedNovelty) {
      if (n.moves_objects) throw std::invalid_argument("novelty '" + spec + "': layout twice");
      n.moves_objects = true;
      continue;
    }
    const auto& presets = DynamicsPresetNames();
    if (std::find(presets.begin(), presets.end(), part) == presets.end()) {
      throw std::invalid_argument("novelty '" + spec + "': unknown part '" + part + "' (one of " +
                                  Choices() + ", joined by '+')");
    }
    if (!n.dynamics.empty())
      throw std::invalid_argument("novelty '" + spec + "': one dynamics preset at most");
    n.dynamics = part;
  }
  if (spec.back() == '+') throw std::invalid_argument("novelty '" + spec + "': ends in '+'");
  return n;
}

std::string CanonicalNovelty(const std::string& spec) {
  const Novelty n = ParseNovelty(spec);
  if (!n.moves_objects) return n.dynamics;
  return n.dynamics.empty() ? std::string(kSeedNovelty)
                            : std::string(kSeedNovelty) + "+" + n.dynamics;
}

void ApplyNovelty(const std::string& spec, TaskOptions* options) {
  const Novelty n = ParseNovelty(spec);
  options->layout = LayoutKind::kNominal;
  if (!n.moves_objects)
    options->novelty_radius = 0;
  else if (options->novelty_radius <= 0)
    options->novelty_radius = kSeedNoveltyRadius;
  if (!n.dynamics.empty()) ApplyDynamicsPreset(n.dynamics, options);
}

}  // namespace mtq::tasks
