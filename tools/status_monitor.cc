#include "tools/status_monitor.h"

#include <cctype>
#include <cstring>
#include <iomanip>
#include <sstream>

#include "core/json.h"

namespace mtq::tools {

StatusMonitor::StatusMonitor(dds::Participant& p, std::string run_id)
    : run_id_(std::move(run_id)),
      reader_(
          p, dds::kStatusTopic, "status_reader",
          [this, identities = &p.identities()](wire::Status& s, const dds::fdds::SampleInfo& info) {
            std::lock_guard<std::mutex> lock(mu_);
            if (s.header().run_id() != run_id_) {
              ++foreign_;
              return;
            }
            // A status row only under its writer's own name (with security).
            if (!identities->WroteAsSender(info, s.header().role(), s.header().sender_id())) {
              ++impersonated_;
              return;
            }
            if (!WellFormedStatus(s)) {
              ++malformed_;
              return;
            }
            auto key = std::make_pair(s.header().role(), s.header().sender_id());
            ProcessStatus& ps = latest_[key];
            if (s.header().seq() < ps.seq && s.pid() == ps.pid) return;  // stale
            ps = {
                s.header().role(), s.header().sender_id(), s.state(),         s.host(),    s.pid(),
                s.header().seq(),  s.header().stamp_ns(),  s.counters_json(), dds::NowNs()};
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

uint64_t StatusMonitor::malformed_dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return malformed_;
}

// Nesting deeper than this is refused: nlohmann's parser is iterative, but
// copying and printing a value recurse, and so does the launcher's json.loads.
constexpr int kMaxJsonDepth = 16;

bool IsJsonObject(const std::string& s) {
  bool too_deep = false;
  const Json j = Json::parse(
      s,
      [&](int depth, Json::parse_event_t, Json&) {
        if (depth > kMaxJsonDepth) too_deep = true;
        return !too_deep;  // discards the rest at once
      },
      /*allow_exceptions=*/false);
  return !too_deep && j.is_object();
}

bool WellFormedStatus(const wire::Status& s) {
  return !s.header().role().empty() && s.header().role().size() <= 64 && s.state().size() <= 64 &&
         s.host().size() <= 256 && s.counters_json().size() <= (1u << 16) &&
         (s.counters_json().empty() || IsJsonObject(s.counters_json()));
}

uint64_t StatusMonitor::impersonated_dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return impersonated_;
}

uint64_t StatusMonitor::foreign_dropped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return foreign_;
}

std::string StatusesToJson(const std::vector<ProcessStatus>& statuses) {
  const uint64_t now = dds::NowNs();
  Json rows = Json::array();
  for (const auto& s : statuses) {
    Json counters = ParseJson(s.counters_json);  // validated on receipt; {} when absent
    if (counters.is_discarded()) counters = Json::object();
    rows.push_back(Json{{"role", s.role},
                        {"id", s.id},
                        {"state", s.state},
                        {"host", s.host},
                        {"pid", s.pid},
                        {"seq", s.seq},
                        {"age_s", now > s.received_ns ? (now - s.received_ns) * 1e-9 : 0.0},
                        {"counters", counters}});
  }
  return JsonText(rows);
}

std::string StatusesToTable(const std::vector<ProcessStatus>& statuses) {
  std::ostringstream os;
  os << std::left << std::setw(16) << "ROLE:ID" << std::setw(10) << "STATE" << std::setw(9) << "PID"
     << std::setw(14) << "HOST"
     << "COUNTERS\n";
  for (const auto& s : statuses) {
    os << std::left << std::setw(16) << (s.role + ":" + std::to_string(s.id)) << std::setw(10)
       << s.state << std::setw(9) << s.pid << std::setw(14) << s.host << s.counters_json << "\n";
  }
  return os.str();
}

}  // namespace mtq::tools
