// mtq-topic: live view of the run's DDS topics, the ROS 2 verbs.
//   mtq-topic --config run.pbtxt list                 every endpoint in the domain
//   mtq-topic --config run.pbtxt info mtq/policy      one topic's type, writers, readers
//   mtq-topic --config run.pbtxt echo mtq/metrics      print samples as one line each
//   mtq-topic --config run.pbtxt hz mtq/transitions    rate, min/max/std dev of the period
//   mtq-topic --config run.pbtxt bw mtq/policy         bytes per second
// --seconds N stops after N seconds (default: until Ctrl-C); --window N
// samples per hz/bw report; --json prints JSON (one object per line; list and
// info one array); echo --field NAME prints one field of each sample.
#include <cmath>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <set>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "core/dds.h"
#include "core/json.h"
#include "core/process.h"

namespace {

using namespace mtq;
namespace fdds = eprosima::fastdds::dds;

// A sample's fields, summarised (large payloads by their size, not dumped).
Json Header(const wire::MsgHeader& h) {
  return Json{{"run", h.run_id()},
              {"from", h.role() + ":" + std::to_string(h.sender_id())},
              {"seq", h.seq()},
              {"policy_version", h.policy_version()}};
}
Json Fields(const wire::Status& s) {
  Json counters = ParseJson(s.counters_json());
  return Json{{"state", s.state()},
              {"host", s.host()},
              {"pid", s.pid()},
              {"counters", counters.is_object() ? counters : Json(s.counters_json())}};
}
Json Fields(const wire::TransitionBatch& s) {
  return Json{{"first_seq", s.first_transition_seq()},
              {"count", s.count()},
              {"incarnation_first_seq", s.incarnation_first_seq()}};
}
Json Fields(const wire::Weights& s) {
  return Json{{"kind", s.kind()}, {"version", s.version()}, {"bytes", s.payload().size()}};
}
Json Fields(const wire::SampleRequest& s) {
  return Json{{"request", s.request_id()}, {"table", s.table()}, {"batch", s.batch_size()}};
}
Json Fields(const wire::SampleReply& s) {
  return Json{{"to", s.requester_role() + ":" + std::to_string(s.requester_id())},
              {"request", s.request_id()},
              {"count", s.batch().count()}};
}
Json Fields(const wire::Metric& s) {
  Json value = ParseJson(s.json());
  return Json{{"name", s.name()}, {"value", value.is_discarded() ? Json(s.json()) : value}};
}
Json Fields(const wire::Control& s) {
  return Json{{"command", s.command()}, {"target", s.target()}, {"args", s.args()}};
}

// How echo prints a sample: the header then its fields (text), one JSON
// object (--json), or the one field --field names.
template <typename T>
std::string Describe(const T& s, bool json, const std::string& field) {
  const Json fields = Fields(s);
  if (!field.empty()) {
    const auto it = fields.find(field);
    if (it == fields.end()) return "";
    return it->is_string() ? it->template get<std::string>() : JsonText(*it);
  }
  if (json) {
    Json all = Json{{"header", Header(s.header())}};
    all.update(fields);
    return JsonText(all);
  }
  std::string line = JsonText(Header(s.header()));
  for (const auto& [k, v] : fields.items())
    line += " " + k + "=" + (v.is_string() ? v.template get<std::string>() : JsonText(v));
  return line;
}

struct Window {
  std::mutex mu;
  std::deque<std::pair<double, uint32_t>> samples;  // (arrival s, bytes), guarded by mu
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct WatchOptions {
  std::string verb;
  int64_t seconds = 0, window = 100;
  bool json = false;
  std::string field;  // echo: print this field only
};

template <typename PubSubT>
int Watch(mtq::dds::Participant& p, const std::string& topic, const std::string& profile,
          const WatchOptions& o) {
  const std::string& verb = o.verb;
  const int64_t seconds = o.seconds, window = o.window;
  using T = typename PubSubT::type;
  Window w;
  PubSubT type;
  mtq::dds::Reader<PubSubT> reader(p, topic, profile, [&](T& s, const fdds::SampleInfo&) {
    if (verb == "echo") {
      const std::string line = Describe(s, o.json, o.field);
      if (!line.empty()) std::cout << line << std::endl;
      return;
    }
    const uint32_t bytes = type.getSerializedSizeProvider(&s)();
    std::lock_guard<std::mutex> lock(w.mu);
    w.samples.emplace_back(Now(), bytes);
    while (static_cast<int64_t>(w.samples.size()) > window) w.samples.pop_front();
  });
  const double t0 = Now();
  while (!SleepOrStop(1000)) {
    if (verb != "echo") {
      std::lock_guard<std::mutex> lock(w.mu);
      const size_t n = w.samples.size();
      if (n < 2) {
        if (o.json) {
          std::cout << JsonText(Json{
                           {"topic", topic}, {"samples", n}, {"writers_matched", reader.matched()}})
                    << std::endl;
        } else {
          std::cout << topic << ": no data yet (" << reader.matched() << " writers matched)"
                    << std::endl;
        }
      } else {
        const double span = w.samples.back().first - w.samples.front().first;
        double mean = span / (n - 1), var = 0, lo = 1e9, hi = 0, bytes = 0;
        for (size_t i = 1; i < n; ++i) {
          const double d = w.samples[i].first - w.samples[i - 1].first;
          var += (d - mean) * (d - mean);
          lo = std::min(lo, d);
          hi = std::max(hi, d);
          bytes += w.samples[i].second;
        }
        const double rate = span > 0 ? (n - 1) / span : 0.0;
        const double bytes_per_s = span > 0 ? bytes / span : 0.0;
        const double std_dev = std::sqrt(var / (n - 1)), mean_bytes = bytes / (n - 1);
        char line[256];
        if (o.json) {
          std::cout << JsonText(Json{{"topic", topic},
                                     {"rate_hz", rate},
                                     {"min_period_s", lo},
                                     {"max_period_s", hi},
                                     {"std_dev_period_s", std_dev},
                                     {"bytes_per_s", bytes_per_s},
                                     {"mean_bytes", mean_bytes},
                                     {"window", n},
                                     {"writers_matched", reader.matched()}})
                    << std::endl;
        } else if (verb == "hz") {
          std::snprintf(line, sizeof(line),
                        "%s: rate %.2f Hz  min %.4f s  max %.4f s  std dev %.5f s  window %zu",
                        topic.c_str(), rate, lo, hi, std_dev, n);
          std::cout << line << std::endl;
        } else {
          std::snprintf(line, sizeof(line), "%s: %.1f KB/s  mean %.1f KB/sample  window %zu",
                        topic.c_str(), bytes_per_s / 1024, mean_bytes / 1024, n);
          std::cout << line << std::endl;
        }
      }
    }
    if (seconds > 0 && Now() - t0 >= seconds) break;
  }
  return 0;
}

class DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    Add("writer", info.info.topicName().to_string(), info.info.typeName().to_string());
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    Add("reader", info.info.topicName().to_string(), info.info.typeName().to_string());
  }
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> Snapshot() {
    std::lock_guard<std::mutex> lock(mu_);
    return topics_;
  }

 private:
  void Add(const std::string& kind, const std::string& topic, const std::string& type) {
    std::lock_guard<std::mutex> lock(mu_);
    auto& c = topics_[{topic, type}];
    (kind == "writer" ? c.first : c.second)++;
  }
  std::mutex mu_;
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> topics_;  // guarded by mu_
};

}  // namespace

int main(int argc, char** argv) {
  WatchOptions o;
  return RunProcess(
      argc, argv, "topic", "Lists, echoes and measures the run's DDS topics.",
      [&](ProcessContext& ctx) {
        const std::vector<std::string>& pos = ctx.positional;  // the verb, then the topic
        if (pos.empty()) throw FlagError("usage: mtq-topic --config C list|echo|hz|bw [TOPIC]");
        o.verb = pos[0];
        const std::string& verb = o.verb;
        if (verb == "info" && pos.size() < 2)
          throw FlagError("usage: mtq-topic --config C info TOPIC");
        mtq::dds::Participant participant(mtq::dds::WatcherDds(ctx.config().dds()));
        if (verb == "list" || verb == "info") {
          DiscoveryListener listener;
          participant.get()->set_listener(&listener);
          SleepOrStop(static_cast<int>(o.seconds > 0 ? o.seconds * 1000 : 2000));
          participant.get()->set_listener(nullptr);
          Json rows = Json::array();
          for (const auto& [key, counts] : listener.Snapshot()) {
            if (verb == "info" && key.first != pos[1]) continue;
            rows.push_back(Json{{"topic", key.first},
                                {"type", key.second},
                                {"writers", counts.first},
                                {"readers", counts.second}});
            if (!o.json)
              std::cout << key.first << "  [" << key.second << "]  writers " << counts.first
                        << "  readers " << counts.second << "\n";
          }
          if (o.json) std::cout << JsonText(rows) << "\n";
          if (verb == "info" && rows.empty()) {
            std::cerr << "mtq-topic: no endpoint of " << pos[1] << " seen\n";
            return 1;
          }
          return 0;
        }
        if (pos.size() < 2 || (verb != "echo" && verb != "hz" && verb != "bw")) {
          throw FlagError("usage: mtq-topic --config C list|info|echo|hz|bw TOPIC");
        }
        const std::string topic = pos[1];
        if (topic == mtq::dds::kStatusTopic)
          return Watch<wire::StatusPubSubType>(participant, topic, "status_reader", o);
        if (topic == mtq::dds::kTransitionsTopic) {
          // A monitor must not take part in flow control: best effort, volatile.
          return Watch<wire::TransitionBatchPubSubType>(participant, topic, "monitor_reader", o);
        }
        if (topic == mtq::dds::kPolicyTopic || topic == mtq::dds::kDiscriminatorTopic) {
          return Watch<wire::WeightsPubSubType>(participant, topic, "policy_reader", o);
        }
        if (topic == mtq::dds::kSampleRequestTopic)
          return Watch<wire::SampleRequestPubSubType>(participant, topic, "sample_request_reader",
                                                      o);
        if (topic == mtq::dds::kSampleReplyTopic)
          return Watch<wire::SampleReplyPubSubType>(participant, topic, "sample_reply_reader", o);
        if (topic == mtq::dds::kMetricsTopic)
          return Watch<wire::MetricPubSubType>(participant, topic, "metrics_reader", o);
        if (topic == mtq::dds::kControlTopic)
          return Watch<wire::ControlPubSubType>(participant, topic, "control_reader", o);
        throw FlagError("unknown topic " + topic +
                        " (mtq/status, mtq/transitions, mtq/policy, mtq/discriminator, "
                        "mtq/sample_request, mtq/sample_reply, mtq/metrics, mtq/control)");
      },
      [&](FlagParser* flags) {
        flags->AddInt("seconds", &o.seconds, "stop after N seconds (0 = until Ctrl-C)");
        flags->AddInt("window", &o.window, "samples per hz/bw estimate");
        flags->AddBool("json", &o.json, "one JSON object per line (list, info: one array)");
        flags->AddString("field", &o.field, "echo: print only this field of each sample");
      });
}
