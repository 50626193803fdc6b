#include "core/drop_tally.h"

#include <spdlog/spdlog.h>

namespace mtq {

DropTally::DropTally(std::string what, const std::vector<std::string>& kinds,
                     std::set<std::string> expected)
    : what_(std::move(what)), expected_(std::move(expected)) {
  for (const std::string& k : kinds) counts_[k] = 0;
}

void DropTally::Drop(const std::string& kind, const std::string& detail, uint64_t n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    counts_[kind] += n;
  }
  uint64_t suppressed = 0;
  if (log_.Allow(&suppressed)) {
    spdlog::log(expected_.count(kind) ? spdlog::level::info : spdlog::level::warn,
                "dropped {} {} sample(s) ({}): {}{}", n, what_, kind, detail,
                suppressed ? " (+" + std::to_string(suppressed) + " more drops not logged)" : "");
  }
}

uint64_t DropTally::Count(const std::string& kind) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = counts_.find(kind);
  return it == counts_.end() ? 0 : it->second;
}

std::map<std::string, uint64_t> DropTally::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counts_;
}

uint64_t DropTally::Total() const {
  std::lock_guard<std::mutex> lock(mu_);
  uint64_t t = 0;
  for (const auto& [k, v] : counts_) t += v;
  return t;
}

Json DropTally::ToJson() const {
  Json o = Json::object();
  for (const auto& [k, v] : Snapshot()) o[k] = v;
  return o;
}

}  // namespace mtq
