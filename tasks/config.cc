// EnvConfig (idl/config.proto) -> TaskOptions.
#include <climits>
#include <stdexcept>

#include "idl/config.pb.h"
#include "tasks/task.h"

namespace mtq::tasks {

TaskOptions OptionsFromConfig(const mtq::config::EnvConfig& c) {
  TaskOptions o;
  o.layout = c.layout() == mtq::config::EnvConfig::METAWORLD ? LayoutKind::kMetaWorld
                                                             : LayoutKind::kNominal;
  o.novelty_radius = c.novelty_radius();
  o.mask_goal = c.mask_goal();
  o.max_episode_steps = c.max_episode_steps() > static_cast<uint32_t>(INT_MAX)
                            ? INT_MAX
                            : static_cast<int>(c.max_episode_steps());
  const auto& d = c.dynamics();
  o.gravity_scale = d.gravity_scale();
  o.friction_scale = d.friction_scale();
  o.mass_scale = d.mass_scale();
  if (d.wind_size() != 0 && d.wind_size() != 3) {
    throw std::invalid_argument("env.dynamics.wind needs 3 values (x, y, z in newtons), got " +
                                std::to_string(d.wind_size()));
  }
  for (int i = 0; i < d.wind_size(); ++i) o.wind[i] = d.wind(i);
  return o;
}

}  // namespace mtq::tasks
