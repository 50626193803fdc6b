#include "core/logging.h"

#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <vector>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace mtq {

std::string LogPattern(const std::string& role, uint32_t id) {
  return "[%Y-%m-%d %H:%M:%S.%e] [%^%l%$] [" + role + ":" + std::to_string(id) + " pid " +
         std::to_string(::getpid()) + "] %v";
}

void InitLogging(const std::string& role, uint32_t id, const std::string& run_dir,
                 const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    throw std::invalid_argument("unknown log level '" + level +
                                "' (trace|debug|info|warn|error|critical|off)");
  }
  std::vector<spdlog::sink_ptr> sinks;
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!run_dir.empty()) {
    const std::filesystem::path dir = std::filesystem::path(run_dir) / "logs";
    std::filesystem::create_directories(dir);
    const std::string file = (dir / (role + "-" + std::to_string(id) + ".log")).string();
    sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file, /*truncate=*/false));
  }
  auto logger = std::make_shared<spdlog::logger>(role, sinks.begin(), sinks.end());
  logger->set_pattern(LogPattern(role, id));
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

bool RateLimitedLog::Allow(uint64_t* suppressed) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < interval_) {
    ++suppressed_;
    return false;
  }
  last_ = now;
  if (suppressed != nullptr) *suppressed = suppressed_;
  suppressed_ = 0;
  return true;
}

}  // namespace mtq
