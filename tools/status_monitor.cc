#include "tools/status_monitor.h"

#include <cctype>
#include <cstring>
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
                if (s.header().role().empty() || s.header().role().size() > 64 ||
                    s.state().size() > 64 || s.host().size() > 256 ||
                    s.counters_json().size() > (1u << 16) ||
                    !(s.counters_json().empty() || IsJsonObject(s.counters_json()))) {
                  ++malformed_;
                  return;
                }
                auto key = std::make_pair(s.header().role(), s.header().sender_id());
                ProcessStatus& ps = latest_[key];
                if (s.header().seq() < ps.seq && s.pid() == ps.pid) return;  // stale
                ps = {
                    s.header().role(), s.header().sender_id(), s.state(),        s.host(), s.pid(),
                    s.header().seq(),  s.header().stamp_ns(),  s.counters_json()};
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

namespace {

// A small strict JSON validator (RFC 8259 syntax), depth-limited.
struct JsonCheck {
  const std::string& s;
  size_t i = 0;
  void Ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  }
  bool Lit(const char* w) {
    const size_t n = std::strlen(w);
    if (s.compare(i, n, w) != 0) return false;
    i += n;
    return true;
  }
  bool String() {
    if (i >= s.size() || s[i] != '"') return false;
    for (++i; i < s.size(); ++i) {
      const unsigned char c = static_cast<unsigned char>(s[i]);
      if (c == '"') {
        ++i;
        return true;
      }
      if (c < 0x20) return false;
      if (c == '\\') {
        if (++i >= s.size()) return false;
        if (s[i] == 'u') {
          for (int k = 0; k < 4; ++k) {
            if (++i >= s.size() || !std::isxdigit(static_cast<unsigned char>(s[i]))) return false;
          }
        } else if (std::strchr("\"\\/bfnrt", s[i]) == nullptr || s[i] == 0) {
          return false;
        }
      }
    }
    return false;
  }
  bool Number() {
    const size_t start = i;
    if (i < s.size() && s[i] == '-') ++i;
    auto digits = [&] {
      const size_t d = i;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      return i > d;
    };
    if (!digits()) return false;
    if (i < s.size() && s[i] == '.' && (++i, !digits())) return false;
    if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
      ++i;
      if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
      if (!digits()) return false;
    }
    return i > start;
  }
  bool Value(int depth) {
    if (depth > 16) return false;
    Ws();
    if (i >= s.size()) return false;
    bool ok = false;
    switch (s[i]) {
      case '{':
        ok = Container(depth, '}', true);
        break;
      case '[':
        ok = Container(depth, ']', false);
        break;
      case '"':
        ok = String();
        break;
      case 't':
        ok = Lit("true");
        break;
      case 'f':
        ok = Lit("false");
        break;
      case 'n':
        ok = Lit("null");
        break;
      default:
        ok = Number();
    }
    Ws();
    return ok;
  }
  bool Container(int depth, char close, bool object) {
    ++i;
    Ws();
    if (i < s.size() && s[i] == close) {
      ++i;
      return true;
    }
    while (true) {
      if (object) {
        Ws();
        if (!String()) return false;
        Ws();
        if (i >= s.size() || s[i++] != ':') return false;
      }
      if (!Value(depth + 1)) return false;
      if (i >= s.size()) return false;
      if (s[i] == ',') {
        ++i;
        continue;
      }
      if (s[i] != close) return false;
      ++i;
      return true;
    }
  }
};

}  // namespace

bool IsJsonObject(const std::string& s) {
  JsonCheck c{s};
  c.Ws();
  if (c.i >= s.size() || s[c.i] != '{') return false;
  return c.Value(0) && c.i == s.size();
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
