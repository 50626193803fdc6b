#include "tasks/novelty.h"

#include <cstdlib>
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
  const std::string spec = name == "wind" ? "wind-1" : name;
  const size_t dash = spec.rfind('-');
  const std::string kind = dash == std::string::npos ? spec : spec.substr(0, dash);
  const std::string value = dash == std::string::npos ? "" : spec.substr(dash + 1);
  const double max = kind == "mass" || kind == "wind" ? 100 : 10;
  if (kind != "gravity" && kind != "wind" && kind != "friction" && kind != "mass") {
    throw std::invalid_argument("unknown dynamics '" + name + "' (one of " + Choices() +
                                ", or gravity-X, wind-X, friction-X, mass-X)");
  }
  char* rest = nullptr;
  const double x = value.empty() ? 0 : std::strtod(value.c_str(), &rest);
  if (value.empty() || rest == nullptr || *rest != '\0' || !(x > 0) || x > max) {
    throw std::invalid_argument("dynamics '" + name + "': the strength after '" + kind +
                                "-' must be a number in (0, " +
                                std::to_string(static_cast<int>(max)) + "]");
  }
  const auto f = static_cast<float>(x);
  if (kind == "gravity") {
    o->gravity_scale = f;
  } else if (kind == "wind") {
    // at 45 degrees in the table plane: every task's slide axis (x for the
    // windows, y for the drawers, both for the puck) feels a share of it
    o->wind = {0.70710678f * f, -0.70710678f * f, 0.f};
  } else if (kind == "friction") {
    o->friction_scale = f;
  } else {
    o->mass_scale = f;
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
    try {
      TaskOptions probe;
      ApplyDynamicsPreset(part, &probe);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("novelty '" + spec + "': " + e.what());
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
