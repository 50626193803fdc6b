#include "tools/status_monitor.h"

#include <iomanip>
#include <sstream>

#include "core/json.h"

namespace mtq::tools {

StatusMonitor::StatusMonitor(dds::Participant& p, std::string run_id)
    : run_id_(std::move(run_id)),
      reader_(p, dds::kStatusTopic, "status_reader",
              [this](wire::Status& s, const dds::fdds::SampleInfo&) {
                std::lock_guard<std::mutex> lock(mu_);
                if (s.header().run_id() != run_id_) {
                  ++foreign_;
                  return;
                }
                auto key = std::make_pair(s.header().role(), s.header().sender_id());
                ProcessStatus& ps = latest_[key];
                if (s.header().seq() < ps.seq && s.pid() == ps.pid) return;  // stale
                ps = {s.header().role(), s.header().sender_id(), s.state(), s.host(), s.pid(),
                      s.header().seq(), s.header().stamp_ns(), s.counters_json()};
              }) {}

std::vector<ProcessStatus> StatusMonitor::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<ProcessStatus> out;
  for (const auto& [key, s] : latest_) out.push_back(s);
  return out;
}

size_t StatusMonitor::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return latest_.size();
}

uint64_t StatusMonitor::foreign_dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return foreign_;
}

std::string StatusesToJson(const std::vector<ProcessStatus>& statuses) {
  const uint64_t now = dds::NowNs();
  std::ostringstream os;
  os << "[";
  for (size_t i = 0; i < statuses.size(); ++i) {
    const auto& s = statuses[i];
    if (i) os << ",";
    const std::string counters = s.counters_json.empty() ? "{}" : s.counters_json;
    os << JsonObject()
              .Add("role", s.role)
              .Add("id", s.id)
              .Add("state", s.state)
              .Add("host", s.host)
              .Add("pid", s.pid)
              .Add("seq", s.seq)
              .Add("age_s", now > s.stamp_ns ? (now - s.stamp_ns) * 1e-9 : 0.0)
              .AddRaw("counters", counters)
              .str();
  }
  os << "]";
  return os.str();
}

std::string StatusesToTable(const std::vector<ProcessStatus>& statuses) {
  std::ostringstream os;
  os << std::left << std::setw(16) << "ROLE:ID" << std::setw(10) << "STATE" << std::setw(9)
     << "PID" << std::setw(14) << "HOST" << "COUNTERS\n";
  for (const auto& s : statuses) {
    os << std::left << std::setw(16) << (s.role + ":" + std::to_string(s.id)) << std::setw(10)
       << s.state << std::setw(9) << s.pid << std::setw(14) << s.host << s.counters_json << "\n";
  }
  return os.str();
}

}  // namespace mtq::tools
